//! FMU states: fmi2GetFMUstate/SetFMUstate/FreeFMUstate keep copies of an instance's
//! `Snapshot` that only this instance may use, and fmi2(De)SerializeFMUstate encode them in the
//! versioned format (magic, GUID, the snapshot in postcard).

use super::instance::{slice, slice_mut, with_allowed, Instance, Snapshot};
use super::states::{call, Call};
use super::types::{fmi2Byte, fmi2Component, fmi2FMUstate, fmi2Status, OK};
use crate::{description, FmuModel};

// Version 2: the PositionController state no longer holds its resources folder.
// Version 3: the VibrationMotor's model holds its start values (theta_start, omega_start), and
// the PositionController's holds the phase-locked law's parameters and state.
// Version 4: the Platform, VibrationMotor and controllers hold the input derivatives set for their
// next step (fmi2SetRealInputDerivatives).
const STATE_MAGIC: &[u8; 8] = b"MRFMUst\x04";

/// A state pointer this instance allocated and still owns.
fn owned_state<'a, M: FmuModel>(
    inst: &Instance<M>,
    state: fmi2FMUstate,
    call: &str,
) -> Result<&'a mut Snapshot<M>, fmi2Status> {
    if state.is_null() {
        return Err(inst.error(&format!("{call}: FMUstate is NULL")));
    }
    if !inst.states.contains(&(state as usize)) {
        return Err(inst.error(&format!("{call}: FMUstate {state:p} was not made by this instance or was freed")));
    }
    Ok(unsafe { &mut *(state as *mut Snapshot<M>) })
}

/// Stores `snapshot` into `*slot`, reusing the state already there if it is one of ours.
fn store_state<M: FmuModel>(
    inst: &mut Instance<M>,
    slot: *mut fmi2FMUstate,
    snapshot: Snapshot<M>,
    call: &str,
) -> fmi2Status {
    if slot.is_null() {
        return inst.error(&format!("{call}: FMUstate pointer is NULL"));
    }
    let existing = unsafe { *slot };
    if existing.is_null() {
        let p = Box::into_raw(Box::new(snapshot)) as fmi2FMUstate;
        inst.states.insert(p as usize);
        unsafe { *slot = p };
    } else {
        match owned_state(inst, existing, call) {
            Ok(s) => *s = snapshot,
            Err(status) => return status,
        }
    }
    OK
}

/// Frees every state `inst` still owns (at fmi2FreeInstance).
pub(crate) fn free_all<M: FmuModel>(inst: &mut Instance<M>) {
    for state in inst.states.drain() {
        drop(unsafe { Box::from_raw(state as *mut Snapshot<M>) });
    }
}

pub unsafe fn get_fmu_state<M: FmuModel>(c: fmi2Component, state: *mut fmi2FMUstate) -> fmi2Status {
    unsafe { get_fmu_state_in::<M>(call::fmi2GetFMUstate, c, state) }
}

pub unsafe fn get_fmu_state_in<M: FmuModel>(call: Call, c: fmi2Component, state: *mut fmi2FMUstate) -> fmi2Status {
    let name = call.name;
    with_allowed::<M>(c, call, |inst| {
        let snapshot = inst.live.clone();
        store_state(inst, state, snapshot, name)
    })
}

pub unsafe fn set_fmu_state<M: FmuModel>(c: fmi2Component, state: fmi2FMUstate) -> fmi2Status {
    unsafe { set_fmu_state_in::<M>(call::fmi2SetFMUstate, c, state) }
}

pub unsafe fn set_fmu_state_in<M: FmuModel>(call: Call, c: fmi2Component, state: fmi2FMUstate) -> fmi2Status {
    let name = call.name;
    with_allowed::<M>(c, call, |inst| match owned_state(inst, state, name) {
        Ok(s) => {
            inst.live = s.clone();
            inst.live.model.adopt_context(&inst.context);
            OK
        }
        Err(status) => status,
    })
}

pub unsafe fn free_fmu_state<M: FmuModel>(c: fmi2Component, state: *mut fmi2FMUstate) -> fmi2Status {
    unsafe { free_fmu_state_in::<M>(call::fmi2FreeFMUstate, c, state) }
}

pub unsafe fn free_fmu_state_in<M: FmuModel>(call: Call, c: fmi2Component, state: *mut fmi2FMUstate) -> fmi2Status {
    let name = call.name;
    with_allowed::<M>(c, call, |inst| {
        if state.is_null() {
            return inst.error(&format!("{name}: FMUstate pointer is NULL"));
        }
        let p = unsafe { *state };
        if p.is_null() {
            return OK;
        }
        if let Err(s) = owned_state(inst, p, name) {
            return s;
        }
        inst.states.remove(&(p as usize));
        drop(unsafe { Box::from_raw(p as *mut Snapshot<M>) });
        unsafe { *state = std::ptr::null_mut() };
        OK
    })
}

/// The versioned encoding: magic, GUID, then the snapshot in postcard.
fn encode<M: FmuModel>(snapshot: &Snapshot<M>) -> Result<Vec<u8>, String> {
    let guid = description::guid::<M>();
    let mut bytes = STATE_MAGIC.to_vec();
    bytes.extend_from_slice(&(guid.len() as u32).to_le_bytes());
    bytes.extend_from_slice(guid.as_bytes());
    postcard::to_extend(snapshot, bytes).map_err(|e| format!("encoding the FMU state: {e}"))
}

fn decode<M: FmuModel>(bytes: &[u8]) -> Result<Snapshot<M>, String> {
    let guid = description::guid::<M>();
    let rest = bytes
        .strip_prefix(STATE_MAGIC.as_slice())
        .ok_or("the bytes are not a serialized FMU state of this project's format version")?;
    let (len, rest) = rest.split_at_checked(4).ok_or("truncated FMU state")?;
    let len = u32::from_le_bytes(len.try_into().unwrap_or_default()) as usize;
    let (their_guid, payload) = rest.split_at_checked(len).ok_or("truncated FMU state")?;
    if their_guid != guid.as_bytes() {
        return Err(format!(
            "the FMU state belongs to another FMU or version (GUID {:?}, this is {guid})",
            String::from_utf8_lossy(their_guid)
        ));
    }
    let (snapshot, tail) =
        postcard::take_from_bytes::<Snapshot<M>>(payload).map_err(|e| format!("corrupt FMU state: {e}"))?;
    if !tail.is_empty() {
        return Err(format!("corrupt FMU state: {} trailing bytes", tail.len()));
    }
    Ok(snapshot)
}

pub unsafe fn serialized_fmu_state_size<M: FmuModel>(
    c: fmi2Component,
    state: fmi2FMUstate,
    size: *mut usize,
) -> fmi2Status {
    unsafe { serialized_fmu_state_size_in::<M>(call::fmi2SerializedFMUstateSize, c, state, size) }
}

pub unsafe fn serialized_fmu_state_size_in<M: FmuModel>(
    call: Call,
    c: fmi2Component,
    state: fmi2FMUstate,
    size: *mut usize,
) -> fmi2Status {
    let name = call.name;
    with_allowed::<M>(c, call, |inst| {
        if size.is_null() {
            return inst.error(&format!("{name}: size is NULL"));
        }
        let snapshot = match owned_state(inst, state, name) {
            Ok(s) => s,
            Err(status) => return status,
        };
        match encode(snapshot) {
            Ok(bytes) => {
                unsafe { *size = bytes.len() };
                OK
            }
            Err(e) => inst.error(&e),
        }
    })
}

pub unsafe fn serialize_fmu_state<M: FmuModel>(
    c: fmi2Component,
    state: fmi2FMUstate,
    out: *mut fmi2Byte,
    size: usize,
) -> fmi2Status {
    unsafe { serialize_fmu_state_in::<M>(call::fmi2SerializeFMUstate, c, state, out, size) }
}

pub unsafe fn serialize_fmu_state_in<M: FmuModel>(
    call: Call,
    c: fmi2Component,
    state: fmi2FMUstate,
    out: *mut fmi2Byte,
    size: usize,
) -> fmi2Status {
    let name = call.name;
    with_allowed::<M>(c, call, |inst| {
        let snapshot = match owned_state(inst, state, name) {
            Ok(s) => s,
            Err(status) => return status,
        };
        let bytes = match encode(snapshot) {
            Ok(b) => b,
            Err(e) => return inst.error(&e),
        };
        if bytes.len() > size {
            return inst.error(&format!("{name}: buffer of {size} bytes is too small, {} needed", bytes.len()));
        }
        let Some(buffer) = (unsafe { slice_mut(out as *mut u8, bytes.len()) }) else {
            return inst.error(&format!("{name}: serializedState is NULL"));
        };
        buffer.copy_from_slice(&bytes);
        OK
    })
}

pub unsafe fn deserialize_fmu_state<M: FmuModel>(
    c: fmi2Component,
    bytes: *const fmi2Byte,
    size: usize,
    state: *mut fmi2FMUstate,
) -> fmi2Status {
    unsafe { deserialize_fmu_state_in::<M>(call::fmi2DeSerializeFMUstate, c, bytes, size, state) }
}

pub unsafe fn deserialize_fmu_state_in<M: FmuModel>(
    call: Call,
    c: fmi2Component,
    bytes: *const fmi2Byte,
    size: usize,
    state: *mut fmi2FMUstate,
) -> fmi2Status {
    let name = call.name;
    with_allowed::<M>(c, call, |inst| {
        let Some(input) = (unsafe { slice(bytes as *const u8, size) }) else {
            return inst.error(&format!("{name}: serializedState is NULL"));
        };
        match decode::<M>(input) {
            Ok(snapshot) if !inst.interface.states().contains_in(inst.interface, snapshot.machine) => inst.error(&format!(
                "{name}: the FMU state is in state {:?}, which a {} instance is never in: it was made by an instance of the other interface",
                snapshot.machine,
                inst.interface.name()
            )),
            Ok(snapshot) => store_state(inst, state, snapshot, name),
            Err(e) => inst.error(&format!("{name}: {e}")),
        }
    })
}
