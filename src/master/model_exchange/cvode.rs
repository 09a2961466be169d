//! A safe wrapper of SUNDIALS' CVODE (7.1, built from the source sundials-sys carries) for the Model Exchange
//! method: variable-order BDF with a dense Newton solver (the base is stiff: a natural
//! frequency of about 1.6e4 rad/s at a damping ratio of 0.1), scalar tolerances, root finding
//! on the stacked event indicators, a stop time for time events, dense output for the output
//! grid and a restart after each event. The master's only `unsafe` outside `importer` is here.

use crate::master::Error;
use std::ffi::{c_char, c_int, c_void, CStr};
use std::ptr;
use sundials_sys as s;

/// What the solver calls back: the derivatives and the event indicators of the whole system
/// at `t` for the states `x`. An error stops the integration and comes back from [`Cvode::step`].
pub trait Rhs {
    fn derivatives(&mut self, t: f64, x: &[f64], dx: &mut [f64]) -> Result<(), Error>;
    fn indicators(&mut self, t: f64, x: &[f64], z: &mut [f64]) -> Result<(), Error>;
}

/// How one [`Cvode::step`] ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StepEnd {
    /// An accepted step, no event.
    Step,
    /// An event indicator changed sign; the time returned is the located root.
    Root,
    /// The stop time was reached exactly.
    StopTime,
}

/// The solver's counters since it was created.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Counters {
    pub steps: u64,
    /// All of them, those for the Jacobians' difference quotients included.
    pub rhs_evaluations: u64,
    pub jacobian_rhs_evaluations: u64,
    pub jacobians: u64,
    pub indicator_evaluations: u64,
}

/// The user data CVODE hands to the callbacks, with the first error they met.
struct Callbacks<'a> {
    rhs: &'a mut dyn Rhs,
    n: usize,
    nz: usize,
    error: Option<Error>,
}

/// CVODE's memory, vectors, matrix and linear solver for a system of `n` states and `nz`
/// event indicators.
pub struct Cvode {
    context: s::SUNContext,
    memory: *mut c_void,
    y: s::N_Vector,
    matrix: s::SUNMatrix,
    linear_solver: s::SUNLinearSolver,
    n: usize,
    nz: usize,
    /// The last message CVODE's error handler gave (boxed: its address is CVODE's eh_data,
    /// which must not change when the solver moves).
    #[allow(clippy::box_collection)]
    last_message: Box<String>,
}

/// The first `n` values of a serial vector.
///
/// # Safety
/// `v` is a live serial N_Vector of at least `n` values, not otherwise borrowed.
unsafe fn values<'v>(v: s::N_Vector, n: usize) -> &'v mut [f64] {
    unsafe { std::slice::from_raw_parts_mut(s::N_VGetArrayPointer(v), n) }
}

fn report(callbacks: &mut Callbacks<'_>, result: Result<(), Error>) -> c_int {
    match result {
        Ok(()) => 0,
        Err(e) => {
            callbacks.error.get_or_insert(e);
            -1
        }
    }
}

unsafe extern "C" fn rhs_callback(t: f64, y: s::N_Vector, ydot: s::N_Vector, data: *mut c_void) -> c_int {
    // SAFETY: `data` is the `Callbacks` that `Cvode::step` set as user data for this call;
    // CVODE passes vectors of the solver's length.
    let callbacks = unsafe { &mut *(data as *mut Callbacks<'_>) };
    let (x, dx) = unsafe { (values(y, callbacks.n), values(ydot, callbacks.n)) };
    let result = callbacks.rhs.derivatives(t, x, dx);
    report(callbacks, result)
}

unsafe extern "C" fn root_callback(t: f64, y: s::N_Vector, gout: *mut f64, data: *mut c_void) -> c_int {
    // SAFETY: as in `rhs_callback`; `gout` has room for the nz indicators of CVodeRootInit.
    let callbacks = unsafe { &mut *(data as *mut Callbacks<'_>) };
    let x = unsafe { values(y, callbacks.n) };
    let z = unsafe { std::slice::from_raw_parts_mut(gout, callbacks.nz) };
    let result = callbacks.rhs.indicators(t, x, z);
    report(callbacks, result)
}

unsafe extern "C" fn error_handler(
    _line: c_int,
    function: *const c_char,
    _file: *const c_char,
    message: *const c_char,
    _code: s::SUNErrCode,
    data: *mut c_void,
    _context: s::SUNContext,
) {
    let text = |p: *const c_char| {
        if p.is_null() {
            String::new()
        } else {
            // SAFETY: CVODE's strings are NUL-terminated.
            unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()
        }
    };
    // SAFETY: `data` is the solver's boxed message, alive as long as the solver.
    let last = unsafe { &mut *(data as *mut String) };
    *last = format!("{}: {}", text(function), text(message));
}

impl Cvode {
    /// A BDF solver at `t0` from `x0`, with `nz` event indicators and the tolerances.
    pub fn new(t0: f64, x0: &[f64], nz: usize, rtol: f64, atol: f64) -> Result<Cvode, Error> {
        // CVODE needs a vector even for a system without states: one dummy state, dx = 0.
        let n = x0.len().max(1);
        let mut context: s::SUNContext = ptr::null_mut();
        // SAFETY: plain SUNDIALS constructors; every pointer is checked before use and owned
        // by the returned value, which frees them in Drop.
        unsafe {
            // SUNDIALS 7: no MPI communicator (SUN_COMM_NULL).
            if s::SUNContext_Create(s::SUN_COMM_NULL, &mut context) != 0 {
                return Err(Error::Simulation("CVODE: SUNContext_Create failed".into()));
            }
            let mut solver = Cvode {
                context,
                memory: s::CVodeCreate(s::CV_BDF, context),
                y: s::N_VNew_Serial(n as _, context),
                matrix: ptr::null_mut(),
                linear_solver: ptr::null_mut(),
                n,
                nz,
                last_message: Box::new(String::new()),
            };
            if solver.memory.is_null() || solver.y.is_null() {
                return Err(Error::Simulation("CVODE: CVodeCreate failed".into()));
            }
            let eh_data = &mut *solver.last_message as *mut String as *mut c_void;
            // SUNDIALS 7: the context's handler stack; ours replaces the default one, which
            // prints to stderr, so that the message reaches the run's error instead.
            solver.check(s::SUNContext_ClearErrHandlers(context), "SUNContext_ClearErrHandlers")?;
            solver.check(
                s::SUNContext_PushErrHandler(context, Some(error_handler), eh_data),
                "SUNContext_PushErrHandler",
            )?;
            solver.load(x0);
            solver.check(s::CVodeInit(solver.memory, Some(rhs_callback), t0, solver.y), "CVodeInit")?;
            solver.check(s::CVodeSStolerances(solver.memory, rtol, atol), "CVodeSStolerances")?;
            solver.matrix = s::SUNDenseMatrix(n as _, n as _, context);
            solver.linear_solver = s::SUNLinSol_Dense(solver.y, solver.matrix, context);
            if solver.matrix.is_null() || solver.linear_solver.is_null() {
                return Err(Error::Simulation("CVODE: SUNLinSol_Dense failed".into()));
            }
            let ls = s::CVodeSetLinearSolver(solver.memory, solver.linear_solver, solver.matrix);
            solver.check(ls, "CVodeSetLinearSolver")?;
            if nz > 0 {
                solver.check(s::CVodeRootInit(solver.memory, nz as c_int, Some(root_callback)), "CVodeRootInit")?;
            }
            // Many steps between two output points are normal here: no bound on their number.
            solver.check(s::CVodeSetMaxNumSteps(solver.memory, -1), "CVodeSetMaxNumSteps")?;
            Ok(solver)
        }
    }

    fn check(&self, flag: c_int, call: &str) -> Result<(), Error> {
        if flag >= 0 {
            return Ok(());
        }
        let why = if self.last_message.is_empty() { "no message".to_string() } else { (*self.last_message).clone() };
        Err(Error::Simulation(format!("CVODE: {call} returned {flag} ({why})")))
    }

    fn load(&mut self, x: &[f64]) {
        // SAFETY: `y` is the solver's own vector of length n.
        let y = unsafe { values(self.y, self.n) };
        y.fill(0.0);
        y[..x.len()].copy_from_slice(x);
    }

    /// The largest step the solver may take.
    pub fn set_max_step(&mut self, h: f64) -> Result<(), Error> {
        // SAFETY: `memory` is a live CVODE memory.
        self.check(unsafe { s::CVodeSetMaxStep(self.memory, h) }, "CVodeSetMaxStep")
    }

    /// The solver stops exactly at `t` (a time event or the stop time).
    pub fn set_stop_time(&mut self, t: f64) -> Result<(), Error> {
        // SAFETY: as above.
        self.check(unsafe { s::CVodeSetStopTime(self.memory, t) }, "CVodeSetStopTime")
    }

    /// Restarts at `t` from `x` (after an event changed the states or the equations).
    pub fn reinit(&mut self, t: f64, x: &[f64]) -> Result<(), Error> {
        self.load(x);
        // SAFETY: as above; `y` has the solver's length.
        self.check(unsafe { s::CVodeReInit(self.memory, t, self.y) }, "CVodeReInit")
    }

    /// One internal step towards `t_out` (never past the stop time): how it ended and the
    /// time reached, with the states there in `x`. The first error of a callback ends it.
    pub fn step(&mut self, rhs: &mut dyn Rhs, t_out: f64, x: &mut [f64]) -> Result<(StepEnd, f64), Error> {
        let mut callbacks = Callbacks { rhs, n: self.n, nz: self.nz, error: None };
        let mut t = 0.0;
        // SAFETY: the user data points at `callbacks`, alive for the whole CVode call and
        // read only by the callbacks during it.
        let flag = unsafe {
            s::CVodeSetUserData(self.memory, &mut callbacks as *mut Callbacks<'_> as *mut c_void);
            let flag = s::CVode(self.memory, t_out, self.y, &mut t, s::CV_ONE_STEP);
            s::CVodeSetUserData(self.memory, ptr::null_mut());
            flag
        };
        if let Some(e) = callbacks.error.take() {
            return Err(e);
        }
        self.check(flag, "CVode")?;
        // SAFETY: as in `load`.
        x.copy_from_slice(&unsafe { values(self.y, self.n) }[..x.len()]);
        let end = match flag {
            s::CV_ROOT_RETURN => StepEnd::Root,
            s::CV_TSTOP_RETURN => StepEnd::StopTime,
            _ => StepEnd::Step,
        };
        Ok((end, t))
    }

    /// The states at `t` within the last step, from the solver's interpolating polynomial.
    pub fn states_at(&mut self, t: f64, x: &mut [f64]) -> Result<(), Error> {
        // SAFETY: a fresh vector of the solver's length, destroyed below.
        unsafe {
            let dky = s::N_VNew_Serial(self.n as _, self.context);
            if dky.is_null() {
                return Err(Error::Simulation("CVODE: N_VNew_Serial failed".into()));
            }
            let flag = s::CVodeGetDky(self.memory, t, 0, dky);
            x.copy_from_slice(&values(dky, self.n)[..x.len()]);
            s::N_VDestroy(dky);
            self.check(flag, "CVodeGetDky")
        }
    }

    /// Which indicators crossed zero at the last [`StepEnd::Root`] (+1 rising, -1 falling, 0 none).
    pub fn roots(&self) -> Vec<i32> {
        let mut found = vec![0 as c_int; self.nz];
        if self.nz > 0 {
            // SAFETY: `found` has room for the nz indicators.
            unsafe { s::CVodeGetRootInfo(self.memory, found.as_mut_ptr()) };
        }
        found
    }

    /// Steps, right-hand-side and indicator evaluations so far (across restarts: CVodeReInit
    /// keeps none, so the caller adds them up; see `super::solve`).
    pub fn counters(&self) -> Counters {
        let (mut steps, mut rhs, mut jac_rhs, mut jacobians, mut g) = (0, 0, 0, 0, 0);
        // SAFETY: `memory` is live; the outputs are plain integers.
        unsafe {
            s::CVodeGetNumSteps(self.memory, &mut steps);
            s::CVodeGetNumRhsEvals(self.memory, &mut rhs);
            s::CVodeGetNumLinRhsEvals(self.memory, &mut jac_rhs);
            s::CVodeGetNumJacEvals(self.memory, &mut jacobians);
            s::CVodeGetNumGEvals(self.memory, &mut g);
        }
        Counters {
            steps: steps as u64,
            rhs_evaluations: (rhs + jac_rhs) as u64,
            jacobian_rhs_evaluations: jac_rhs as u64,
            jacobians: jacobians as u64,
            indicator_evaluations: g as u64,
        }
    }
}

impl Drop for Cvode {
    fn drop(&mut self) {
        // SAFETY: each pointer is null or owned by this solver, freed once.
        unsafe {
            if !self.memory.is_null() {
                s::CVodeFree(&mut self.memory);
            }
            if !self.linear_solver.is_null() {
                s::SUNLinSolFree(self.linear_solver);
            }
            if !self.matrix.is_null() {
                s::SUNMatDestroy(self.matrix);
            }
            if !self.y.is_null() {
                s::N_VDestroy(self.y);
            }
            s::SUNContext_Free(&mut self.context);
        }
    }
}
