//! Reads and writes of a Real through its byte offset in a variables struct (the offsets
//! `Variables::real_offsets` gives). Used by the FFI layer's hot path and by the check of the
//! offsets in `description`.

use crate::Variables;

/// The Real at byte `offset` of `vars`.
///
/// # Safety
/// `offset` is an entry of `V::real_offsets()` other than `NOT_REAL` (by the `Variables`
/// contract, the offset of an f64 field of V). Unaligned access: a model struct could be packed.
#[inline(always)]
pub(crate) unsafe fn read_real<V: Variables>(vars: &V, offset: u32) -> f64 {
    unsafe { (vars as *const V as *const u8).add(offset as usize).cast::<f64>().read_unaligned() }
}

/// # Safety
/// As for `read_real`.
#[inline(always)]
pub(crate) unsafe fn write_real<V: Variables>(vars: &mut V, offset: u32, value: f64) {
    unsafe { (vars as *mut V as *mut u8).add(offset as usize).cast::<f64>().write_unaligned(value) }
}
