//! Where each variable and constraint sits in the NLP.

use std::ops::Range;

/// The multiple-shooting layout of the decision vector and of the constraints.
///
/// Decision vector (`n = N (nx + nu) + nx`, plus `N` with corridor slacks):
///
/// ```text
/// w = [z_0, u_0, z_1, u_1, ..., z_{N-1}, u_{N-1}, z_N]            (hard corridor)
/// w = [z_0, u_0, ..., z_N, s_1, ..., s_N]                           (soft corridor)
/// ```
///
/// With a soft corridor ([`Layout::with_corridor_slacks`]) one slack `s_k >= 0` (m) per
/// step `k = 1..=N` follows the shooting variables, at the END of `w` (so the stage indices
/// are the same either way); both corridor rows of step `k` share it.
///
/// `z_0` is a variable pinned by the equality rows `z_0 - z_init = 0`, so the variable
/// bounds never depend on the per-step data. Constraint rows, in order:
///
/// 1. initial state, `nx` rows: `z_0 - z_init = 0`;
/// 2. dynamics, `nx` rows per `k = 0..N-1`: `z_{k+1} - F(z_k, u_k) = 0`;
/// 3. corridor, 2 rows per `k = 1..=N` (left, then right boundary):
///    `a_x x_k + a_y y_k - b <= 0` (hard), `a_x x_k + a_y y_k - b - s_k <= 0` (soft); with the
///    body's outline ([`Layout::with_corridor_points_per_side`] 2), 4 rows per step: the left
///    boundary at the body's front and rear left corners, then the right boundary at its
///    front and rear right corners ([`crate::CorridorFootprint`]);
/// 4. user constraints `g(z_k) <= 0`, for `k = 1..=N` in order, as many per step as given;
/// 5. model-owned stage constraints (only when the vehicle has the limit, see
///    [`Layout::with_model_rows`]), after every other row so that the rows above keep their
///    indices: lateral acceleration, 2 rows per `k = 0..N-1`, at both ends of the interval
///    in which `u_k` is held: `-a_max <= a_lat(z_k, u_k) <= a_max` and
///    `-a_max <= a_lat(F(z_k, u_k), u_k) <= a_max`; then steering rate, 1 row per `k = 0..N-1`:
///    `|delta_k - delta_{k-1}| <= rate dt` (for `k = 0`, `delta_0 - delta_prev` against the
///    previously applied steering angle; unbounded when the problem has none).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Layout {
    horizon: usize,
    nx: usize,
    nu: usize,
    /// `user_start[k - 1]` = first user row of step `k`; one more entry at the end.
    user_start: Vec<usize>,
    /// Whether the lateral-acceleration rows exist.
    lateral: bool,
    /// Whether the steering-rate rows exist.
    steer_rate: bool,
    /// One corridor slack per step at the end of `w`.
    slacks: bool,
    /// Corridor rows per boundary and step: 1 (the reference point) or 2 (the body's front
    /// and rear corners).
    corridor_per_side: usize,
}

/// Which point of the vehicle a corridor row keeps inside its boundary.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum CorridorPoint {
    /// The model's reference point.
    ReferencePoint,
    /// The body's front corner on the boundary's side.
    FrontCorner,
    /// The body's rear corner on the boundary's side.
    RearCorner,
}

/// What a constraint row is (see [`Layout`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum RowKind {
    /// `z_0,i - z_init,i = 0`.
    Initial {
        /// State component.
        i: usize,
    },
    /// `z_{k+1,i} - F_i(z_k, u_k) = 0`.
    Dynamics {
        /// Step of the starting state, `0..N`.
        k: usize,
        /// State component.
        i: usize,
    },
    /// A corridor boundary at step `k = 1..=N`.
    Corridor {
        /// Step.
        k: usize,
        /// `0`: left boundary, `1`: right boundary.
        side: usize,
        /// The point of the vehicle the row keeps inside.
        point: CorridorPoint,
    },
    /// User constraint number `index` at step `k = 1..=N`.
    User {
        /// Step.
        k: usize,
        /// Index in the step's list.
        index: usize,
    },
    /// The lateral acceleration within `±a_max` while `u_k` is held, `k = 0..N-1`: at the
    /// start of the interval, `a_lat(z_k, u_k)`, or at its end, `a_lat(F(z_k, u_k), u_k)`.
    LateralAccel {
        /// Stage.
        k: usize,
        /// `false`: at `t_k`; `true`: at the end of the interval, just before `u_{k+1}`.
        end: bool,
    },
    /// `delta_k - delta_{k-1}` within `±rate dt`, `k = 0..N-1` (`k = 0`: against the
    /// previously applied steering angle).
    SteerRate {
        /// Stage.
        k: usize,
    },
}

impl std::fmt::Display for RowKind {
    /// For people: `dynamics of state component 0 from step k = 3`, `corridor left boundary
    /// at step k = 5`, …
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match *self {
            RowKind::Initial { i } => write!(f, "initial value of state component {i}"),
            RowKind::Dynamics { k, i } => {
                write!(f, "dynamics of state component {i} from step k = {k}")
            }
            RowKind::Corridor { k, side, point } => {
                let side = if side == 0 { "left" } else { "right" };
                match point {
                    CorridorPoint::ReferencePoint => {
                        write!(f, "corridor {side} boundary at step k = {k}")
                    }
                    CorridorPoint::FrontCorner => write!(
                        f,
                        "corridor {side} boundary at the body's front {side} corner at step k = {k}"
                    ),
                    CorridorPoint::RearCorner => write!(
                        f,
                        "corridor {side} boundary at the body's rear {side} corner at step k = {k}"
                    ),
                }
            }
            RowKind::User { k, index } => write!(f, "user constraint {index} at step k = {k}"),
            RowKind::LateralAccel { k, end } => write!(
                f,
                "lateral acceleration at the {} of stage k = {k}",
                if end { "end" } else { "start" }
            ),
            RowKind::SteerRate { k } => write!(f, "steering rate at stage k = {k}"),
        }
    }
}

/// `row 12 (dynamics of state component 0 from step k = 3)`, or `row 12` for a row beyond
/// the layout.
pub(crate) fn describe_row(layout: &Layout, row: usize) -> String {
    match layout.row_kind(row) {
        Some(kind) => format!("row {row} ({kind})"),
        None => format!("row {row}"),
    }
}

impl Layout {
    /// The layout for horizon `horizon`, `nx` states, `nu` controls and
    /// `user_counts[k - 1]` user constraints at step `k`.
    ///
    /// `user_counts` must have `horizon` entries; missing entries count as 0 and extra
    /// ones are ignored.
    pub fn new(horizon: usize, nx: usize, nu: usize, user_counts: &[usize]) -> Self {
        let mut user_start = Vec::with_capacity(horizon + 1);
        let mut row = nx + horizon * nx + 2 * horizon;
        for k in 0..horizon {
            user_start.push(row);
            row += user_counts.get(k).copied().unwrap_or(0);
        }
        user_start.push(row);
        Self {
            horizon,
            nx,
            nu,
            user_start,
            lateral: false,
            steer_rate: false,
            slacks: false,
            corridor_per_side: 1,
        }
    }

    /// The same layout with `points` (1 or 2; anything else counts as 1) corridor rows per
    /// boundary and step: 2 for the body's outline ([`crate::CorridorFootprint::Rectangle`]).
    pub fn with_corridor_points_per_side(mut self, points: usize) -> Self {
        let points = if points == 2 { 2 } else { 1 };
        let extra = 2 * self.horizon * points;
        let before = 2 * self.horizon * self.corridor_per_side;
        for s in &mut self.user_start {
            *s = *s - before + extra;
        }
        self.corridor_per_side = points;
        self
    }

    /// Corridor rows per boundary and step: 1 (the reference point) or 2 (the body's corners).
    pub fn corridor_points_per_side(&self) -> usize {
        self.corridor_per_side
    }

    /// The same layout with the model-owned rows: `lateral` adds the `2N`
    /// lateral-acceleration rows, `steer_rate` the `N` steering-rate rows, after every
    /// other row.
    pub fn with_model_rows(mut self, lateral: bool, steer_rate: bool) -> Self {
        self.lateral = lateral;
        self.steer_rate = steer_rate;
        self
    }

    /// The same layout with (`true`) or without (`false`) one corridor slack `s_k` per step
    /// `k = 1..=N` appended to the decision vector (see [`Layout`]).
    pub fn with_corridor_slacks(mut self, slacks: bool) -> Self {
        self.slacks = slacks;
        self
    }

    /// Whether the corridor rows have slacks (a soft corridor).
    pub fn has_corridor_slacks(&self) -> bool {
        self.slacks
    }

    /// Index in `w` of the corridor slack `s_k`, `k = 1..=N`; `None` for a hard corridor or
    /// any other `k`.
    pub fn slack_index(&self, k: usize) -> Option<usize> {
        (self.slacks && (1..=self.horizon).contains(&k))
            .then(|| self.num_shooting_variables() + k - 1)
    }

    /// The indices of all corridor slacks in `w` (empty for a hard corridor).
    pub fn slack_range(&self) -> Range<usize> {
        let s = self.num_shooting_variables();
        if self.slacks {
            s..s + self.horizon
        } else {
            s..s
        }
    }

    /// Number of shooting variables `N (nx + nu) + nx` (states and controls, no slacks).
    pub fn num_shooting_variables(&self) -> usize {
        self.horizon * (self.nx + self.nu) + self.nx
    }

    /// Horizon `N`.
    pub fn horizon(&self) -> usize {
        self.horizon
    }
    /// Number of states `nx`.
    pub fn nx(&self) -> usize {
        self.nx
    }
    /// Number of controls `nu`.
    pub fn nu(&self) -> usize {
        self.nu
    }
    /// Number of variables `n = N (nx + nu) + nx`, plus `N` slacks for a soft corridor.
    pub fn num_variables(&self) -> usize {
        self.num_shooting_variables() + if self.slacks { self.horizon } else { 0 }
    }
    /// Number of constraint rows `m`.
    pub fn num_constraints(&self) -> usize {
        self.all_steer_rate_rows().end
    }
    /// Index in `w` of the first component of `z_k`, `k = 0..=N`.
    pub fn state_index(&self, k: usize) -> usize {
        k * (self.nx + self.nu)
    }
    /// Index in `w` of the first component of `u_k`, `k = 0..N`.
    pub fn control_index(&self, k: usize) -> usize {
        k * (self.nx + self.nu) + self.nx
    }
    /// The indices of `z_k` in `w`.
    pub fn state_range(&self, k: usize) -> Range<usize> {
        let s = self.state_index(k);
        s..s + self.nx
    }
    /// The indices of `u_k` in `w`.
    pub fn control_range(&self, k: usize) -> Range<usize> {
        let s = self.control_index(k);
        s..s + self.nu
    }
    /// Rows `z_0 - z_init = 0`.
    pub fn initial_rows(&self) -> Range<usize> {
        0..self.nx
    }
    /// Rows `z_{k+1} - F(z_k, u_k) = 0`, `k = 0..N` (empty for any other `k`).
    pub fn dynamics_rows(&self, k: usize) -> Range<usize> {
        if k >= self.horizon {
            return 0..0;
        }
        let s = self.nx * (1 + k);
        s..s + self.nx
    }
    /// All dynamics rows.
    pub fn all_dynamics_rows(&self) -> Range<usize> {
        self.nx..self.nx * (1 + self.horizon)
    }
    /// The corridor rows of step `k = 1..=N` (empty for any other `k`): left then right
    /// boundary, [`Layout::corridor_points_per_side`] rows each.
    pub fn corridor_rows(&self, k: usize) -> Range<usize> {
        if k == 0 || k > self.horizon {
            return 0..0;
        }
        let per_step = 2 * self.corridor_per_side;
        let s = self.nx * (1 + self.horizon) + per_step * (k - 1);
        s..s + per_step
    }
    /// All corridor rows.
    pub fn all_corridor_rows(&self) -> Range<usize> {
        let s = self.nx * (1 + self.horizon);
        s..s + 2 * self.corridor_per_side * self.horizon
    }
    /// The user-constraint rows of step `k = 1..=N` (empty for any other `k`).
    pub fn user_rows(&self, k: usize) -> Range<usize> {
        if k == 0 || k > self.horizon {
            return 0..0;
        }
        self.user_start[k - 1]..self.user_start[k]
    }
    /// All user-constraint rows.
    pub fn all_user_rows(&self) -> Range<usize> {
        self.user_start[0]..self.user_start[self.horizon]
    }
    /// All lateral-acceleration rows (empty when the vehicle has no such limit).
    pub fn all_lateral_accel_rows(&self) -> Range<usize> {
        let s = self.user_start[self.horizon];
        s..s + if self.lateral { 2 * self.horizon } else { 0 }
    }
    /// The two lateral-acceleration rows of stage `k = 0..N-1` (start, end of the interval
    /// `u_k` is held), empty when there are none.
    pub fn lateral_accel_rows(&self, k: usize) -> Range<usize> {
        if !self.lateral || k >= self.horizon {
            return 0..0;
        }
        let s = self.all_lateral_accel_rows().start + 2 * k;
        s..s + 2
    }
    /// All steering-rate rows (empty when the vehicle has no such limit).
    pub fn all_steer_rate_rows(&self) -> Range<usize> {
        let s = self.all_lateral_accel_rows().end;
        s..s + if self.steer_rate { self.horizon } else { 0 }
    }
    /// The steering-rate row of stage `k = 0..N-1` (`delta_k - delta_{k-1}`), if there is one.
    pub fn steer_rate_row(&self, k: usize) -> Option<usize> {
        (self.steer_rate && k < self.horizon).then(|| self.all_steer_rate_rows().start + k)
    }
    /// All model-owned rows (lateral acceleration, then steering rate).
    pub fn all_model_rows(&self) -> Range<usize> {
        self.all_lateral_accel_rows().start..self.all_steer_rate_rows().end
    }

    /// Number of user constraints at each step `k = 1..=N`.
    pub fn user_counts(&self) -> impl Iterator<Item = usize> + '_ {
        self.user_start.windows(2).map(|w| w[1] - w[0])
    }

    /// What row `row` is; `None` past the last row.
    pub fn row_kind(&self, row: usize) -> Option<RowKind> {
        let nx = self.nx;
        if row < nx {
            return Some(RowKind::Initial { i: row });
        }
        if self.all_dynamics_rows().contains(&row) {
            let r = row - nx;
            return Some(RowKind::Dynamics {
                k: r / nx,
                i: r % nx,
            });
        }
        if self.all_corridor_rows().contains(&row) {
            let r = row - self.all_corridor_rows().start;
            let p = self.corridor_per_side;
            let point = match (p, r % p) {
                (1, _) => CorridorPoint::ReferencePoint,
                (_, 0) => CorridorPoint::FrontCorner,
                _ => CorridorPoint::RearCorner,
            };
            return Some(RowKind::Corridor {
                k: r / (2 * p) + 1,
                side: (r / p) % 2,
                point,
            });
        }
        if row >= self.num_constraints() {
            return None;
        }
        if self.all_lateral_accel_rows().contains(&row) {
            let r = row - self.all_lateral_accel_rows().start;
            return Some(RowKind::LateralAccel {
                k: r / 2,
                end: r % 2 == 1,
            });
        }
        if self.all_steer_rate_rows().contains(&row) {
            let k = row - self.all_steer_rate_rows().start;
            return Some(RowKind::SteerRate { k });
        }
        // The last step whose first user row is <= row.
        let k = self.user_start.partition_point(|&s| s <= row);
        Some(RowKind::User {
            k,
            index: row - self.user_start[k - 1],
        })
    }

    /// Writes into `out` the guess `prev` shifted by one step, the usual MPC warm start:
    /// `z_k <- z_{k+1}`, `u_k <- u_{k+1}`, the last control and state repeated; corridor slacks
    /// likewise, `s_k <- s_{k+1}`, `s_N` repeated. `prev` and
    /// `out` must both have [`Layout::num_variables`] entries (otherwise nothing is written
    /// and `false` is returned).
    pub fn shift_guess(&self, prev: &[f64], out: &mut [f64]) -> bool {
        let n = self.num_variables();
        if prev.len() != n || out.len() != n {
            return false;
        }
        let stride = self.nx + self.nu;
        let shooting = self.num_shooting_variables();
        let tail = shooting - stride;
        out[..tail].copy_from_slice(&prev[stride..shooting]);
        let slacks = self.slack_range();
        if !slacks.is_empty() {
            let (s, e) = (slacks.start, slacks.end);
            out[s..e - 1].copy_from_slice(&prev[s + 1..e]);
            out[e - 1] = prev[e - 1];
        }
        if self.horizon >= 1 {
            // u_{N-1} <- u_{N-1} (repeated), z_N <- z_N (repeated).
            let u_last = self.control_range(self.horizon - 1);
            out[u_last.clone()].copy_from_slice(&prev[u_last]);
            let z_last = self.state_range(self.horizon);
            out[z_last.clone()].copy_from_slice(&prev[z_last]);
        }
        true
    }
}
