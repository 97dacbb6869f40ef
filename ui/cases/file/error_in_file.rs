// An error inside a model file is reported as FILE:LINE:COL at the macro call. The path is
// relative to the CARGO_MANIFEST_DIR of the crate trybuild builds (in the target folder);
// tests/ui.rs copies cases/file/broken.bg there first.
bgdsl::model!(file = "broken.bg");

fn main() {}
