// The model file does not exist.
bgdsl::model!(file = "does_not_exist.bg");

fn main() {}
