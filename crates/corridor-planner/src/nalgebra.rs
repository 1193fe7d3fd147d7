//! A [`Plan`]'s trajectory as `nalgebra` matrices, for robotics stacks that work in
//! `nalgebra`. Available with feature `nalgebra` (off by default).
//!
//! The matrices are **copies**: a plan keeps its states and controls as `Vec<State>` and
//! `Vec<Control>`, structs of named `f64` fields without a guaranteed layout, so a view
//! without copying would need `unsafe`, which this crate forbids. Each state is a column
//! (`[x, y, psi, v]`), as `nalgebra` stores a matrix column by column.
//!
//! ```
//! use corridor_api::{Control, State};
//! use corridor_planner::Plan;
//!
//! let mut plan = Plan::default();
//! plan.states = vec![State::new(0.75, 0.0, 0.0, 10.0), State::new(1.5, 0.01, 0.02, 10.1)];
//! plan.controls = vec![Control::new(1.0, 0.02), Control::new(0.5, 0.0)];
//! let z = plan.state_matrix(); // 4 x N: z_1..z_N
//! assert_eq!(z.shape(), (4, 2));
//! assert_eq!(z[(0, 1)], 1.5);
//! assert_eq!(z.column(1)[3], 10.1);
//! let u = plan.control_matrix(); // 2 x N: u_0..u_{N-1}
//! assert_eq!(u[(0, 0)], 1.0);
//! ```

use crate::Plan;
use ::nalgebra::{Matrix2xX, Matrix4xX, Vector2, Vector4};

impl Plan {
    /// The planned states `z_1..z_N` as a `4 x N` matrix, one column `[x, y, psi, v]` per
    /// state (a copy).
    pub fn state_matrix(&self) -> Matrix4xX<f64> {
        // Column-major: each state's four numbers are one column.
        let n = self.states.len();
        Matrix4xX::from_iterator(
            n,
            self.states.iter().flat_map(|z| Vector4::from(*z).data.0[0]),
        )
    }

    /// The planned controls `u_0..u_{N-1}` as a `2 x N` matrix, one column
    /// `[accel, steer]` per control (a copy).
    pub fn control_matrix(&self) -> Matrix2xX<f64> {
        let n = self.controls.len();
        Matrix2xX::from_iterator(
            n,
            self.controls
                .iter()
                .flat_map(|u| Vector2::from(*u).data.0[0]),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use corridor_api::{Control, State};

    #[test]
    fn columns_are_the_plan_in_order_and_an_empty_plan_is_empty() {
        let mut plan = Plan::default();
        assert_eq!(plan.state_matrix().shape(), (4, 0));
        assert_eq!(plan.control_matrix().shape(), (2, 0));
        plan.states = (1..=30)
            .map(|k| State::new(k as f64, 0.1 * k as f64, 0.01, 10.0))
            .collect();
        plan.controls = (0..30)
            .map(|k| Control::new(0.1, k as f64 * 1e-3))
            .collect();
        let z = plan.state_matrix();
        let u = plan.control_matrix();
        assert_eq!((z.ncols(), u.ncols()), (30, 30));
        for (k, s) in plan.states.iter().enumerate() {
            assert_eq!(z.column(k).as_slice(), &s.to_array());
        }
        for (k, c) in plan.controls.iter().enumerate() {
            assert_eq!(u.column(k).as_slice(), &c.to_array());
        }
    }
}
