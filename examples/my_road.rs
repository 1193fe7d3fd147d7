//! Your own road behind the paper's API: implement the three callables for your data and
//! let the planner drive. Run with `cargo run --release --example my_road`.
//!
//! The road here is a roundabout-like circle of radius 30 m, 6 m wide, with a parked car to
//! keep out of, and a speed limit that drops on the second half of the lap. None of this code
//! knows the vehicle: swapping the vehicle model changes nothing here.

use corridor::api::{
    Constraint, ConstraintGenerator, CorridorSample, DesiredSpeed, DriveableCorridor, State,
};
use corridor::backends::Backend;
use corridor::models::{KinematicBicycle, Plant, VehicleModel};
use corridor::planner::PlannerSettings;
use corridor::{KinematicPlanner, WithBackend};

/// A circular road around `(0, 0)`, driven counter-clockwise.
struct CircleRoad {
    /// Radius of the centre line, m.
    radius: f64,
    /// Half width of the corridor, m.
    half_width: f64,
}

impl CircleRoad {
    /// Angle (rad) of the point of the centre line closest to `(x, y)`.
    fn angle(&self, x: f64, y: f64) -> f64 {
        y.atan2(x)
    }
}

impl DriveableCorridor for CircleRoad {
    /// The centre line `s` m further along the circle from the projection of `(x, y)`.
    fn driveable_corridor(&self, x: f64, y: f64, s: f64) -> CorridorSample {
        let a = self.angle(x, y) + s / self.radius;
        let (sn, cs) = a.sin_cos();
        CorridorSample::new(
            self.radius * cs,
            self.radius * sn,
            a + std::f64::consts::FRAC_PI_2, // heading: tangent, counter-clockwise
            self.half_width,
            self.half_width,
        )
    }
}

/// 8 m/s on the upper half of the circle, 5 m/s on the lower half.
struct SpeedLimit;

impl DesiredSpeed for SpeedLimit {
    fn desired_speed(&self, _x: f64, y: f64, _k: usize) -> f64 {
        if y >= 0.0 {
            8.0
        } else {
            5.0
        }
    }
}

/// A parked car on the centre line at 3 o'clock, kept out by a 1.8 m circle.
struct ParkedCar {
    x: f64,
    y: f64,
}

impl ConstraintGenerator for ParkedCar {
    fn constraint_generator(&self, _z: &State, _k: usize) -> Vec<Constraint> {
        vec![Constraint::keep_out_circle(self.x, self.y, 1.8)]
    }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let road = CircleRoad {
        radius: 30.0,
        half_width: 3.0,
    };
    let parked = ParkedCar { x: 30.0, y: 0.0 };
    // Start at 6 o'clock, heading along the road (east), at 5 m/s.
    let mut state = State::new(0.0, -30.0, 0.0, 5.0);

    let car = KinematicBicycle::paper();
    // The backend is a typed choice (or `"ipopt".parse::<Backend>()?` from a name).
    let mut planner =
        KinematicPlanner::with_backend(car, PlannerSettings::default(), Backend::Ipopt)?;
    let plant = Plant::new(car, 10)?;
    let dt = planner.settings().dt();

    let mut closest = f64::INFINITY;
    for i in 0..400 {
        let plan = planner.step(&state, &SpeedLimit, &road, &parked)?;
        let z = plant.step(&car.model_state(&state), &plan.control, dt);
        state = car.api_state(&z);
        closest = closest.min(((state.x - parked.x).powi(2) + (state.y - parked.y).powi(2)).sqrt());
        if i % 40 == 0 {
            let off = (state.x.hypot(state.y) - road.radius).abs();
            println!(
                "t = {:5.2} s  ({:6.2}, {:6.2}) m  v = {:4.2} m/s  off centre {:4.2} m  a = {:5.2} m/s²  delta = {:5.3} rad  [{}]",
                i as f64 * dt,
                state.x,
                state.y,
                state.v,
                off,
                plan.control.accel,
                plan.control.steer,
                plan.diagnostics.status.label()
            );
        }
    }
    println!("closest approach to the parked car: {closest:.2} m (keep-out radius 1.8 m)");
    Ok(())
}
