//! The table form of the fingertip (loops over constant sparse arrays) computes the same
//! derivative, Jacobian and energy as the straight-line form.

use bgdsl_generated::{fingertip as straight, tables::fingertip as tables};

/// A small seeded generator (xorshift), to keep this crate free of dev-dependencies.
fn states(seed: u64, count: usize) -> Vec<[f64; 56]> {
    let mut s = seed;
    (0..count)
        .map(|_| {
            core::array::from_fn(|_| {
                s ^= s << 13;
                s ^= s >> 7;
                s ^= s << 17;
                (s as f64 / u64::MAX as f64 - 0.5) * 2e-3
            })
        })
        .collect()
}

fn rel(a: &[f64], b: &[f64]) -> f64 {
    let scale = b.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    a.iter()
        .zip(b)
        .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()))
        / scale
}

macro_rules! compare {
    ($scene:ident) => {
        for x in states(0x9e37_79b9_7f4a_7c15, 100) {
            let (mut a, mut b) = ([0.0; 56], [0.0; 56]);
            straight::$scene::derivative(0.0, &x, &[], &mut a);
            tables::$scene::derivative(0.0, &x, &[], &mut b);
            assert!(
                rel(&b, &a) <= 1e-12,
                "{}: derivative {}",
                stringify!($scene),
                rel(&b, &a)
            );
            let (mut ja, mut jb) = (
                [0.0; straight::$scene::JAC_NNZ],
                [0.0; tables::$scene::JAC_NNZ],
            );
            straight::$scene::jacobian(0.0, &x, &[], &mut ja);
            tables::$scene::jacobian(0.0, &x, &[], &mut jb);
            assert_eq!(ja, jb, "the Jacobian values are the same constants");
            let (ea, eb) = (
                straight::$scene::energy(0.0, &x, &[]),
                tables::$scene::energy(0.0, &x, &[]),
            );
            assert!(
                (ea - eb).abs() <= 1e-12 * ea.abs(),
                "{}: energy {ea} vs {eb}",
                stringify!($scene)
            );
        }
    };
}

#[test]
fn table_form_agrees_with_straight_line() {
    compare!(case1);
    compare!(case3_undamped);
    compare!(case3_damped);
    compare!(case4);
    compare!(case5);
}
