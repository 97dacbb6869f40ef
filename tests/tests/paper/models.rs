//! The models that several modules compile, expanded once for the whole binary.

bgdsl::model!(file = "../models/fingertip.bg");
bgdsl::model!(file = "../models/rc_loads.bg");
bgdsl::model!(file = "../models/two_mass_loads.bg");
