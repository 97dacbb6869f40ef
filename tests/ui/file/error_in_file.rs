// An error inside a model file is reported as FILE:LINE:COL at the macro call. The path is
// relative to the CARGO_MANIFEST_DIR of the crate trybuild builds, target/tests/trybuild/*/.
bgdsl::model!(file = "../../../../tests/ui/file/broken.bg");

fn main() {}
