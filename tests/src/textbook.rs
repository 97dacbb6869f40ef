//! The textbook models' equations, derived by hand from the textbooks (the comment block of
//! each `models/*.bg` file names them), one [`Case`] per model and scene. These are the
//! independent references the generated code and the run-time twin are checked against: they
//! share nothing with the compiler but the parameter values.
//!
//! States are in the order the compiler numbers them (element declaration order), inputs in
//! source declaration order.

use nalgebra::DMatrix;

/// `f(t, x, u)`.
pub type Rhs = Box<dyn Fn(f64, &[f64], &[f64]) -> Vec<f64>>;
/// `E(x)`.
pub type Energy = Box<dyn Fn(&[f64]) -> f64>;
/// `(source power, dissipation)` at `(t, x, u)`.
pub type Powers = Box<dyn Fn(f64, &[f64], &[f64]) -> (f64, f64)>;

/// The constant coefficients of a linear scene, `dx = A x + B u + c(t)`.
pub struct Linear {
    pub a: DMatrix<f64>,
    pub b: DMatrix<f64>,
}

/// One scene of one textbook model, by hand.
pub struct Case {
    /// The file stem in `models/` (also the model name).
    pub model: &'static str,
    pub scene: &'static str,
    /// Typical magnitude of each state, for random sampling.
    pub x_scale: Vec<f64>,
    /// Typical magnitude of each input.
    pub u_scale: Vec<f64>,
    /// Times are sampled in `[0, t_max]` (the scene's horizon).
    pub t_max: f64,
    /// The state equations.
    pub rhs: Rhs,
    /// The stored energy.
    pub energy: Energy,
    /// Power delivered by all sources and power dissipated in all resistors.
    pub powers: Powers,
    /// `Some` for linear scenes.
    pub linear: Option<Linear>,
    /// The energy is a quadratic form, so central differences give its gradient exactly up to
    /// rounding.
    pub quadratic_energy: bool,
}

impl Case {
    /// The path of the model file, relative to the tests crate (the tests' working directory).
    pub fn path(&self) -> String {
        format!("../models/{}.bg", self.model)
    }

    /// `f(t, x, u)` of the hand-derived equations.
    pub fn rhs(&self, t: f64, x: &[f64], u: &[f64]) -> Vec<f64> {
        (self.rhs)(t, x, u)
    }
}

fn mat(rows: &[&[f64]]) -> DMatrix<f64> {
    let (n, m) = (rows.len(), rows.first().map_or(0, |r| r.len()));
    DMatrix::from_fn(n, m, |i, j| rows[i][j])
}

fn empty_b(n: usize) -> DMatrix<f64> {
    DMatrix::zeros(n, 0)
}

/// `models/mass_spring_damper.bg`: `m q'' + c q' + k q = F`, states `[mass.p, spring.q]`.
pub fn mass_spring_damper(scene: &'static str) -> Case {
    let (mut m, mut k, mut c, f0) = (2.0, 50.0, 3.0, 1.0);
    let mut force: Option<f64> = Some(f0); // None: the force is input u[0]
    match scene {
        "nominal" => {}
        "undamped" => {
            c = 0.0;
            force = Some(0.0);
        }
        "driven" => force = None,
        "heavy" => {
            m = 4.0;
            k = 80.0;
        }
        _ => panic!("no scene {scene}"),
    }
    let f = move |u: &[f64]| force.unwrap_or_else(|| u[0]);
    Case {
        model: "mass_spring_damper",
        scene,
        x_scale: vec![2.0, 0.2],
        u_scale: if force.is_none() { vec![2.0] } else { vec![] },
        t_max: 10.0,
        rhs: Box::new(move |_t, x, u| {
            let (p, q) = (x[0], x[1]);
            vec![f(u) - k * q - c * p / m, p / m]
        }),
        energy: Box::new(move |x| x[0] * x[0] / (2.0 * m) + 0.5 * k * x[1] * x[1]),
        powers: Box::new(move |_t, x, u| {
            let v = x[0] / m;
            (f(u) * v, c * v * v)
        }),
        linear: Some(Linear {
            a: mat(&[&[-c / m, -k], &[1.0 / m, 0.0]]),
            b: if force.is_none() {
                mat(&[&[1.0], &[0.0]])
            } else {
                empty_b(2)
            },
        }),
        quadratic_energy: true,
    }
}

/// `models/series_rlc.bg`: states `[inductor.p (flux), capacitor.q (charge)]`.
pub fn series_rlc(scene: &'static str) -> Case {
    let (l, cap, mut r, mut v0) = (0.1, 1.0e-3, 2.0, 5.0);
    let mut sine = false;
    let mut driven = false;
    match scene {
        "nominal" => {}
        "lossless" => {
            r = 0.0;
            v0 = 0.0;
        }
        "sine" => sine = true,
        "driven" => driven = true,
        _ => panic!("no scene {scene}"),
    }
    let volt = move |t: f64, u: &[f64]| {
        if driven {
            u[0]
        } else if sine {
            v0 * (80.0 * t).sin()
        } else {
            v0
        }
    };
    Case {
        model: "series_rlc",
        scene,
        x_scale: vec![0.02, 5.0e-3],
        u_scale: if driven { vec![10.0] } else { vec![] },
        t_max: 0.5,
        rhs: Box::new(move |t, x, u| {
            let (lam, q) = (x[0], x[1]);
            vec![volt(t, u) - r * lam / l - q / cap, lam / l]
        }),
        energy: Box::new(move |x| x[0] * x[0] / (2.0 * l) + x[1] * x[1] / (2.0 * cap)),
        powers: Box::new(move |t, x, u| {
            let i = x[0] / l;
            (volt(t, u) * i, r * i * i)
        }),
        linear: Some(Linear {
            a: mat(&[&[-r / l, -1.0 / cap], &[1.0 / l, 0.0]]),
            b: if driven {
                mat(&[&[1.0], &[0.0]])
            } else {
                empty_b(2)
            },
        }),
        quadratic_energy: true,
    }
}

/// `models/dc_motor.bg`: states `[winding.p (flux), rotor.p (angular momentum)]`, inputs (scene
/// `driven`) `[supply voltage, load torque effort]`.
pub fn dc_motor(scene: &'static str) -> Case {
    let (ra, la, kk, jr, b) = (1.2, 0.05, 0.08, 2.0e-4, 1.0e-4);
    let (mut v0, mut tl) = (12.0, 0.02);
    let (mut switched, mut driven) = (false, false);
    match scene {
        "nominal" => {}
        "no_load" => tl = 0.0,
        "coast" => {
            v0 = 0.0;
            tl = 0.0;
        }
        "switched" => switched = true,
        "driven" => driven = true,
        _ => panic!("no scene {scene}"),
    }
    // The supply voltage and the effort of the load source (-T_L: it opposes rotation).
    let efforts = move |t: f64, u: &[f64]| {
        if driven {
            (u[0], u[1])
        } else if switched {
            (if t >= 0.1 { v0 } else { 0.0 }, -tl)
        } else {
            (v0, -tl)
        }
    };
    Case {
        model: "dc_motor",
        scene,
        x_scale: vec![0.5, 0.05],
        u_scale: if driven { vec![24.0, 0.05] } else { vec![] },
        t_max: 0.5,
        rhs: Box::new(move |t, x, u| {
            let (lam, h) = (x[0], x[1]);
            let (i, w) = (lam / la, h / jr);
            let (v, load) = efforts(t, u);
            vec![v - ra * i - kk * w, kk * i - b * w + load]
        }),
        energy: Box::new(move |x| x[0] * x[0] / (2.0 * la) + x[1] * x[1] / (2.0 * jr)),
        powers: Box::new(move |t, x, u| {
            let (i, w) = (x[0] / la, x[1] / jr);
            let (v, load) = efforts(t, u);
            (v * i + load * w, ra * i * i + b * w * w)
        }),
        linear: Some(Linear {
            a: mat(&[&[-ra / la, -kk / jr], &[kk / la, -b / jr]]),
            b: if driven {
                mat(&[&[1.0, 0.0], &[0.0, 1.0]])
            } else {
                empty_b(2)
            },
        }),
        quadratic_energy: true,
    }
}

/// `models/quarter_car.bg`: states `[body.p, wheel.p, suspension.q, tyre.q]`.
pub fn quarter_car(scene: &'static str) -> Case {
    let (ms, mu, ks, mut cs, kt, mut g) = (250.0, 35.0, 16000.0, 1000.0, 160000.0, 9.81);
    let (mut bump, mut driven) = (false, false);
    match scene {
        "nominal" => {}
        "bump" => bump = true,
        "passive_free" => {
            g = 0.0;
            cs = 0.0;
        }
        "driven" => driven = true,
        _ => panic!("no scene {scene}"),
    }
    // Road velocity: pulse(0.5, 0.1, 0.2) is 0.5 on [0.1, 0.2).
    let road = move |t: f64, u: &[f64]| {
        if driven {
            u[0]
        } else if bump && (0.1..0.2).contains(&t) {
            0.5
        } else {
            0.0
        }
    };
    Case {
        model: "quarter_car",
        scene,
        x_scale: vec![300.0, 40.0, 0.2, 0.03],
        u_scale: if driven { vec![1.0] } else { vec![] },
        t_max: 3.0,
        rhs: Box::new(move |t, x, u| {
            let (ps, pu, qs, qt) = (x[0], x[1], x[2], x[3]);
            let (vs, vu) = (ps / ms, pu / mu);
            let fs = ks * qs + cs * (vu - vs);
            vec![fs - ms * g, kt * qt - fs - mu * g, vu - vs, road(t, u) - vu]
        }),
        energy: Box::new(move |x| {
            x[0] * x[0] / (2.0 * ms)
                + x[1] * x[1] / (2.0 * mu)
                + 0.5 * ks * x[2] * x[2]
                + 0.5 * kt * x[3] * x[3]
        }),
        powers: Box::new(move |t, x, u| {
            let (vs, vu) = (x[0] / ms, x[1] / mu);
            let tyre_force = kt * x[3];
            (
                -ms * g * vs - mu * g * vu + tyre_force * road(t, u),
                cs * (vu - vs) * (vu - vs),
            )
        }),
        linear: Some(Linear {
            a: mat(&[
                &[-cs / ms, cs / mu, ks, 0.0],
                &[cs / ms, -cs / mu, -ks, kt],
                &[-1.0 / ms, 1.0 / mu, 0.0, 0.0],
                &[0.0, -1.0 / mu, 0.0, 0.0],
            ]),
            b: if driven {
                mat(&[&[0.0], &[0.0], &[0.0], &[1.0]])
            } else {
                empty_b(4)
            },
        }),
        quadratic_energy: true,
    }
}

/// `models/hydraulic_piston.bg`: states `[chamber.q (volume), mass.p, spring.q]`.
pub fn hydraulic_piston(scene: &'static str) -> Case {
    let (ps, rv, cf, mut area, m, k, mut c) = (1.0e6, 1.0e9, 1.0e-11, 1.0e-3, 5.0, 2.0e4, 200.0);
    let mut driven = false;
    match scene {
        "nominal" => {}
        "frictionless" => c = 0.0,
        "large_piston" => area = 2.0e-3,
        "driven" => driven = true,
        _ => panic!("no scene {scene}"),
    }
    let supply = move |u: &[f64]| if driven { u[0] } else { ps };
    Case {
        model: "hydraulic_piston",
        scene,
        x_scale: vec![2.0e-5, 1.0, 0.1],
        u_scale: if driven { vec![2.0e6] } else { vec![] },
        t_max: 0.2,
        rhs: Box::new(move |_t, x, u| {
            let (vol, p, xs) = (x[0], x[1], x[2]);
            let pressure = vol / cf;
            let q_in = (supply(u) - pressure) / rv;
            let v = p / m;
            vec![q_in - area * v, area * pressure - k * xs - c * v, v]
        }),
        energy: Box::new(move |x| {
            x[0] * x[0] / (2.0 * cf) + x[1] * x[1] / (2.0 * m) + 0.5 * k * x[2] * x[2]
        }),
        powers: Box::new(move |_t, x, u| {
            let q_in = (supply(u) - x[0] / cf) / rv;
            let v = x[1] / m;
            (supply(u) * q_in, rv * q_in * q_in + c * v * v)
        }),
        linear: Some(Linear {
            a: mat(&[
                &[-1.0 / (rv * cf), -area / m, 0.0],
                &[area / cf, -c / m, -k],
                &[0.0, 1.0 / m, 0.0],
            ]),
            b: if driven {
                mat(&[&[1.0 / rv], &[0.0], &[0.0]])
            } else {
                empty_b(3)
            },
        }),
        quadratic_energy: true,
    }
}

/// `models/parallel_capacitors.bg`: state `[c1.q]`; `c2` is in derivative causality.
pub fn parallel_capacitors(scene: &'static str) -> Case {
    let (mut v0, r, c1, mut c2) = (10.0, 1000.0, 1.0e-4, 3.0e-4);
    let mut driven = false;
    match scene {
        "nominal" => {}
        "discharge" => v0 = 0.0,
        "unequal" => c2 = 1.0e-6,
        "driven" => driven = true,
        _ => panic!("no scene {scene}"),
    }
    let supply = move |u: &[f64]| if driven { u[0] } else { v0 };
    Case {
        model: "parallel_capacitors",
        scene,
        x_scale: vec![2.0e-3],
        u_scale: if driven { vec![20.0] } else { vec![] },
        t_max: 2.0,
        rhs: Box::new(move |_t, x, u| {
            let e = x[0] / c1;
            let i = (supply(u) - e) / r;
            vec![c1 * i / (c1 + c2)]
        }),
        energy: Box::new(move |x| {
            let e = x[0] / c1;
            0.5 * (c1 + c2) * e * e
        }),
        powers: Box::new(move |_t, x, u| {
            let i = (supply(u) - x[0] / c1) / r;
            (supply(u) * i, r * i * i)
        }),
        linear: Some(Linear {
            a: mat(&[&[-1.0 / (r * (c1 + c2))]]),
            b: if driven {
                mat(&[&[c1 / (r * (c1 + c2))]])
            } else {
                empty_b(1)
            },
        }),
        quadratic_energy: true,
    }
}

/// `models/duffing.bg`: states `[mass.p, spring.q]`; nonlinear.
pub fn duffing(scene: &'static str) -> Case {
    let (m, k, mut k3, mut b, v0, mut f0, w) = (1.0, 1.0, 5.0, 0.2, 0.05, 0.8, 1.2);
    let mut driven = false;
    match scene {
        "nominal" => {}
        "free" => f0 = 0.0,
        "conservative" => {
            f0 = 0.0;
            b = 0.0;
        }
        "softening" => k3 = -0.5,
        "driven" => driven = true,
        _ => panic!("no scene {scene}"),
    }
    let force = move |t: f64, u: &[f64]| {
        if driven { u[0] } else { f0 * (w * t).cos() }
    };
    Case {
        model: "duffing",
        scene,
        x_scale: vec![2.0, 1.5],
        u_scale: if driven { vec![2.0] } else { vec![] },
        t_max: 50.0,
        rhs: Box::new(move |t, x, u| {
            let (p, q) = (x[0], x[1]);
            let v = p / m;
            vec![
                force(t, u) - k * q - k3 * q * q * q - b * (v / v0).tanh(),
                v,
            ]
        }),
        energy: Box::new(move |x| {
            x[0] * x[0] / (2.0 * m) + 0.5 * k * x[1] * x[1] + 0.25 * k3 * x[1].powi(4)
        }),
        powers: Box::new(move |t, x, u| {
            let v = x[0] / m;
            (force(t, u) * v, b * (v / v0).tanh() * v)
        }),
        linear: None,
        quadratic_energy: false,
    }
}

/// Every textbook model with its scenes, in the order of the model files' declarations.
pub const SCENES: &[(&str, &[&str])] = &[
    (
        "mass_spring_damper",
        &["nominal", "undamped", "driven", "heavy"],
    ),
    ("series_rlc", &["nominal", "lossless", "sine", "driven"]),
    (
        "dc_motor",
        &["nominal", "no_load", "coast", "switched", "driven"],
    ),
    (
        "quarter_car",
        &["nominal", "bump", "passive_free", "driven"],
    ),
    (
        "hydraulic_piston",
        &["nominal", "frictionless", "large_piston", "driven"],
    ),
    (
        "parallel_capacitors",
        &["nominal", "discharge", "unequal", "driven"],
    ),
    (
        "duffing",
        &["nominal", "free", "conservative", "softening", "driven"],
    ),
];

/// The hand-derived case of `model`/`scene`.
pub fn case(model: &str, scene: &'static str) -> Case {
    match model {
        "mass_spring_damper" => mass_spring_damper(scene),
        "series_rlc" => series_rlc(scene),
        "dc_motor" => dc_motor(scene),
        "quarter_car" => quarter_car(scene),
        "hydraulic_piston" => hydraulic_piston(scene),
        "parallel_capacitors" => parallel_capacitors(scene),
        "duffing" => duffing(scene),
        _ => panic!("no textbook model {model}"),
    }
}

/// Every case.
pub fn all() -> Vec<Case> {
    SCENES
        .iter()
        .flat_map(|(m, scenes)| scenes.iter().map(move |s| case(m, s)))
        .collect()
}

/// Lists every generated textbook scene as `(model, scene, Box<dyn System>)`; expands the
/// `bgdsl::model!` invocations for the seven files, so call it once at a test file's top level
/// as `bgdsl_tests::textbook_models!();`, which defines `fn generated_scenes()` and
/// `fn generated_linear()` (the `A` and `B` constants of the linear scenes).
#[macro_export]
macro_rules! textbook_models {
    () => {
        bgdsl::model!(file = "../models/mass_spring_damper.bg");
        bgdsl::model!(file = "../models/series_rlc.bg");
        bgdsl::model!(file = "../models/dc_motor.bg");
        bgdsl::model!(file = "../models/quarter_car.bg");
        bgdsl::model!(file = "../models/hydraulic_piston.bg");
        bgdsl::model!(file = "../models/parallel_capacitors.bg");
        bgdsl::model!(file = "../models/duffing.bg");

        $crate::textbook_models!(@list
            linear {
                mass_spring_damper: nominal undamped driven heavy;
                series_rlc: nominal lossless sine driven;
                dc_motor: nominal no_load coast switched driven;
                quarter_car: nominal bump passive_free driven;
                hydraulic_piston: nominal frictionless large_piston driven;
                parallel_capacitors: nominal discharge unequal driven;
            }
            nonlinear {
                duffing: nominal free conservative softening driven;
            }
        );
    };
    (@list linear { $($lm:ident : $($ls:ident)*;)* } nonlinear { $($nm:ident : $($ns:ident)*;)* }) => {
        /// Every generated scene of the textbook models.
        #[allow(dead_code)]
        fn generated_scenes() -> Vec<(&'static str, &'static str, Box<dyn bgdsl::System>)> {
            vec![
                $($((stringify!($lm), stringify!($ls),
                    Box::new($lm::$ls::Scene) as Box<dyn bgdsl::System>),)*)*
                $($((stringify!($nm), stringify!($ns),
                    Box::new($nm::$ns::Scene) as Box<dyn bgdsl::System>),)*)*
            ]
        }
        /// `(model, scene, LINEAR, A, B)` of the linear textbook scenes, as row vectors (`A`
        /// densified from its sparse `A_VALUES`).
        #[allow(dead_code)]
        fn generated_linear() -> Vec<(&'static str, &'static str, bool, Vec<Vec<f64>>, Vec<Vec<f64>>)> {
            vec![
                $($((stringify!($lm), stringify!($ls), $lm::$ls::LINEAR,
                    bgdsl::dense::<f64, { $lm::$ls::N }>(
                        &$lm::$ls::JAC_ROWS, &$lm::$ls::JAC_COLS, &$lm::$ls::A_VALUES,
                    ).iter().map(|r| r.to_vec()).collect(),
                    $lm::$ls::B.iter().map(|r| r.to_vec()).collect()),)*)*
            ]
        }
        /// `LINEAR` of the nonlinear textbook scenes.
        #[allow(dead_code)]
        fn generated_nonlinear_flags() -> Vec<(&'static str, &'static str, bool)> {
            vec![$($((stringify!($nm), stringify!($ns), $nm::$ns::LINEAR),)*)*]
        }
    };
}
