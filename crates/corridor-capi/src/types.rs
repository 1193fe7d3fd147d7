//! The plain-data types shared with C.

/// The vehicle's state as higher-level software sees it.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct CorridorState {
    /// Position, m.
    pub x: f64,
    /// Position, m.
    pub y: f64,
    /// Heading, rad (counter-clockwise from +x).
    pub psi: f64,
    /// Speed, m/s.
    pub v: f64,
}

impl From<CorridorState> for corridor_api::State {
    fn from(s: CorridorState) -> Self {
        corridor_api::State::new(s.x, s.y, s.psi, s.v)
    }
}

impl From<corridor_api::State> for CorridorState {
    fn from(s: corridor_api::State) -> Self {
        Self {
            x: s.x,
            y: s.y,
            psi: s.psi,
            v: s.v,
        }
    }
}

/// A control: longitudinal acceleration and front steering angle.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct CorridorControl {
    /// Acceleration, m/s².
    pub accel: f64,
    /// Front steering angle, rad.
    pub steer: f64,
}

impl From<corridor_api::Control> for CorridorControl {
    fn from(u: corridor_api::Control) -> Self {
        Self {
            accel: u.accel,
            steer: u.steer,
        }
    }
}

impl From<CorridorControl> for corridor_api::Control {
    fn from(u: CorridorControl) -> Self {
        corridor_api::Control::new(u.accel, u.steer)
    }
}

/// What `driveable_corridor(x, y, s)` returns: the corridor `s` metres ahead along the road.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct CorridorSample {
    /// Centre point, m.
    pub center_x: f64,
    /// Centre point, m.
    pub center_y: f64,
    /// Direction of travel along the centre line at the centre point, rad.
    pub heading: f64,
    /// Distance from the centre point to the left boundary, m (≥ 0).
    pub left: f64,
    /// Distance from the centre point to the right boundary, m (≥ 0).
    pub right: f64,
}

impl From<CorridorSample> for corridor_api::CorridorSample {
    fn from(c: CorridorSample) -> Self {
        corridor_api::CorridorSample::new(c.center_x, c.center_y, c.heading, c.left, c.right)
    }
}

/// Buffers the caller owns, into which a step writes the planned trajectory. Either pointer
/// may be NULL (that part is not written); a non-NULL one must point to at least its `_len`
/// elements.
#[repr(C)]
#[derive(Clone, Copy, Debug)]
pub struct CorridorPlanBuffers {
    /// `N + 1` planned states, the first the measured one (`corridor_planner_horizon` gives `N`).
    pub states: *mut CorridorState,
    /// Length of `states` (elements).
    pub states_len: usize,
    /// `N` planned controls, the first the one to apply.
    pub controls: *mut CorridorControl,
    /// Length of `controls` (elements).
    pub controls_len: usize,
}

/// The summary of one step.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct CorridorPlanInfo {
    /// The control to apply now.
    pub control: CorridorControl,
    /// Whether the plan is a fallback (the solver did not deliver a usable plan; the control is
    /// still safe to apply: braking in lane, or the previous plan shifted).
    pub fallback: bool,
    /// Whether the step ran out of its deadline.
    pub deadline_missed: bool,
    /// Solver iterations of the step.
    pub iterations: usize,
    /// Time in the solver, s.
    pub solve_time_s: f64,
    /// The applied plan's objective.
    pub objective: f64,
    /// Its largest constraint violation (m, m/s, …).
    pub max_violation: f64,
}
