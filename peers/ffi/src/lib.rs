//! The run-time twin behind a C ABI, for peers that call it from another language: SciPy's
//! `solve_ivp` on the contact press (`peers/scipy/contact_bench.py` loads this library with
//! ctypes and calls the twin's right-hand side and sparse Jacobian).
//!
//! A handle is made by [`bgdsl_twin_load`] from a model file and a scene without inputs, and
//! freed by [`bgdsl_twin_free`]. Sizes come from [`bgdsl_twin_n`], [`bgdsl_twin_nnz`] and
//! [`bgdsl_twin_n_outputs`]; every array argument must have that many entries. The Jacobian's
//! values follow the pattern [`bgdsl_twin_pattern`] writes (row-major, as
//! `System::jacobian_rows/cols`; a pair may repeat, and repeated entries add up).

use bgdsl::System;
use bgdsl_runtime::{RuntimeModel, Scene};
use std::ffi::{CStr, c_char};

/// A loaded scene.
pub struct Twin {
    scene: Scene,
}

/// Loads `path` and picks `scene`; null (with the reason on stderr) when the file does not
/// load, has no such scene, or the scene has inputs.
///
/// # Safety
/// `path` and `scene` are NUL-terminated strings.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn bgdsl_twin_load(path: *const c_char, scene: *const c_char) -> *mut Twin {
    if path.is_null() || scene.is_null() {
        return std::ptr::null_mut();
    }
    // SAFETY: both are non-null NUL-terminated strings, as the caller guarantees.
    let (path, scene) = unsafe { (CStr::from_ptr(path), CStr::from_ptr(scene)) };
    let (Ok(path), Ok(name)) = (path.to_str(), scene.to_str()) else {
        eprintln!("bgdsl_twin_load: the path and scene must be UTF-8");
        return std::ptr::null_mut();
    };
    let model = match RuntimeModel::load(std::path::Path::new(path)) {
        Ok(m) => m,
        Err(e) => {
            eprintln!("{e}");
            return std::ptr::null_mut();
        }
    };
    match model.scene(name) {
        Some(s) if s.n_inputs() == 0 => Box::into_raw(Box::new(Twin { scene: s })),
        Some(_) => {
            eprintln!("{path}: scene `{name}` has inputs; give it its loads as time functions");
            std::ptr::null_mut()
        }
        None => {
            eprintln!("{path}: no scene `{name}`");
            std::ptr::null_mut()
        }
    }
}

/// Frees a handle of [`bgdsl_twin_load`] (null is ignored).
///
/// # Safety
/// `twin` is null or a handle not yet freed.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn bgdsl_twin_free(twin: *mut Twin) {
    if !twin.is_null() {
        // SAFETY: a live handle made by Box::into_raw in bgdsl_twin_load.
        drop(unsafe { Box::from_raw(twin) });
    }
}

/// The handle as a reference.
///
/// # Safety
/// `twin` is a live handle.
unsafe fn get<'a>(twin: *const Twin) -> &'a Scene {
    // SAFETY: the caller passes a live handle of bgdsl_twin_load.
    unsafe { &(*twin).scene }
}

/// A slice over `n` entries at `p`.
///
/// # Safety
/// `p` points to `n` readable `T`.
unsafe fn slice<'a, T>(p: *const T, n: usize) -> &'a [T] {
    // SAFETY: the caller guarantees `n` readable entries.
    unsafe { std::slice::from_raw_parts(p, n) }
}

/// A mutable slice over `n` entries at `p`.
///
/// # Safety
/// `p` points to `n` writable `T`, aliased by nothing else during the call.
unsafe fn slice_mut<'a, T>(p: *mut T, n: usize) -> &'a mut [T] {
    // SAFETY: the caller guarantees `n` writable, unaliased entries.
    unsafe { std::slice::from_raw_parts_mut(p, n) }
}

/// Number of states.
///
/// # Safety
/// `twin` is a live handle.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn bgdsl_twin_n(twin: *const Twin) -> usize {
    // SAFETY: as this function's.
    unsafe { get(twin) }.n_states()
}

/// Number of Jacobian entries of the pattern.
///
/// # Safety
/// `twin` is a live handle.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn bgdsl_twin_nnz(twin: *const Twin) -> usize {
    // SAFETY: as this function's.
    unsafe { get(twin) }.jacobian_nnz()
}

/// Number of outputs.
///
/// # Safety
/// `twin` is a live handle.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn bgdsl_twin_n_outputs(twin: *const Twin) -> usize {
    // SAFETY: as this function's.
    unsafe { get(twin) }.n_outputs()
}

/// Writes the Jacobian's pattern (`nnz` rows and columns).
///
/// # Safety
/// `twin` is a live handle; `rows` and `cols` hold `nnz` entries each.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn bgdsl_twin_pattern(twin: *const Twin, rows: *mut usize, cols: *mut usize) {
    // SAFETY: a live handle; the arrays have the pattern's length.
    unsafe {
        let s = get(twin);
        let nnz = s.jacobian_nnz();
        slice_mut(rows, nnz).copy_from_slice(s.jacobian_rows());
        slice_mut(cols, nnz).copy_from_slice(s.jacobian_cols());
    }
}

/// Writes the initial state (`n`).
///
/// # Safety
/// `twin` is a live handle; `x` holds `n` entries.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn bgdsl_twin_initial(twin: *const Twin, x: *mut f64) {
    // SAFETY: a live handle; `x` has `n` entries.
    unsafe {
        let s = get(twin);
        s.initial_state(slice_mut(x, s.n_states()));
    }
}

/// Writes `dx = f(t, x)` (`n` each).
///
/// # Safety
/// `twin` is a live handle; `x` and `dx` hold `n` entries and do not overlap.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn bgdsl_twin_rhs(twin: *const Twin, t: f64, x: *const f64, dx: *mut f64) {
    // SAFETY: a live handle; the arrays have `n` entries and do not overlap.
    unsafe {
        let s = get(twin);
        let n = s.n_states();
        s.derivative(t, slice(x, n), &[], slice_mut(dx, n));
    }
}

/// Writes the Jacobian's values at `(t, x)` in the order of the pattern (`nnz`).
///
/// # Safety
/// `twin` is a live handle; `x` holds `n` entries, `values` `nnz`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn bgdsl_twin_jacobian(
    twin: *const Twin,
    t: f64,
    x: *const f64,
    values: *mut f64,
) {
    // SAFETY: a live handle; the arrays have their lengths and do not overlap.
    unsafe {
        let s = get(twin);
        s.jacobian(
            t,
            slice(x, s.n_states()),
            &[],
            slice_mut(values, s.jacobian_nnz()),
        );
    }
}

/// Writes the outputs at `(t, x)` (`n_outputs`).
///
/// # Safety
/// `twin` is a live handle; `x` holds `n` entries, `y` `n_outputs`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn bgdsl_twin_outputs(twin: *const Twin, t: f64, x: *const f64, y: *mut f64) {
    // SAFETY: a live handle; the arrays have their lengths and do not overlap.
    unsafe {
        let s = get(twin);
        s.outputs(t, slice(x, s.n_states()), &[], slice_mut(y, s.n_outputs()));
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::ffi::CString;

    /// The handle's functions equal the twin's own, called directly.
    #[test]
    fn the_c_abi_is_the_twin() {
        let path = CString::new(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../models/contact_cylinder.bg"
        ))
        .unwrap();
        let scene = CString::new("paper").unwrap();
        // SAFETY: valid strings; the handle is used while live and freed once.
        unsafe {
            let h = bgdsl_twin_load(path.as_ptr(), scene.as_ptr());
            assert!(!h.is_null());
            let twin = get(h);
            let (n, nnz) = (bgdsl_twin_n(h), bgdsl_twin_nnz(h));
            assert_eq!((n, nnz), (twin.n_states(), twin.jacobian_nnz()));
            let x: Vec<f64> = (0..n).map(|i| 1e-5 * ((i * 7 % 11) as f64 - 5.0)).collect();
            let (mut a, mut b) = (vec![0.0; n], vec![0.0; n]);
            bgdsl_twin_rhs(h, 0.5, x.as_ptr(), a.as_mut_ptr());
            twin.derivative(0.5, &x, &[], &mut b);
            assert_eq!(a, b);
            let (mut ja, mut jb) = (vec![0.0; nnz], vec![0.0; nnz]);
            bgdsl_twin_jacobian(h, 0.5, x.as_ptr(), ja.as_mut_ptr());
            twin.jacobian(0.5, &x, &[], &mut jb);
            assert_eq!(ja, jb);
            let (mut r, mut c) = (vec![0; nnz], vec![0; nnz]);
            bgdsl_twin_pattern(h, r.as_mut_ptr(), c.as_mut_ptr());
            assert_eq!(
                (&r[..], &c[..]),
                (twin.jacobian_rows(), twin.jacobian_cols())
            );
            bgdsl_twin_free(h);
            let bad = CString::new("no_such_scene").unwrap();
            assert!(bgdsl_twin_load(path.as_ptr(), bad.as_ptr()).is_null());
        }
    }
}
