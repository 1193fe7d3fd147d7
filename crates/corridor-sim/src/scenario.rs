//! Scenarios as data (TOML), and the higher-level software they stand for: a scenario turns
//! into the three callables of the paper's API at every control period.

use crate::road::Road;
use corridor_api::{Constraint, ConstraintGenerator, DesiredSpeed, State};
use serde::{Deserialize, Serialize};
use std::path::Path;
use thiserror::Error;

/// A scenario could not be read or makes no sense.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum ScenarioError {
    /// The file could not be read.
    #[error("cannot read scenario file {path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// What the OS said.
        #[source]
        source: std::io::Error,
    },
    /// The TOML is malformed or has a missing/unknown key or a wrong type (the message names
    /// the key and the line).
    #[error("invalid scenario TOML: {0}")]
    Parse(String),
    /// A key inside `[road]`, `[desired_speed]` or a `[[constraints]]` entry holds a value of
    /// the wrong type. (The TOML parser reports these against the section, not the key,
    /// because those sections are selected by their `kind`; this names the key.)
    #[error("invalid scenario TOML: `{key}` must be {expected}, found {found}")]
    WrongType {
        /// The key (dotted path, e.g. `constraints[0].radius_m`).
        key: String,
        /// What it must be.
        expected: &'static str,
        /// The TOML type found.
        found: &'static str,
    },
    /// A value is out of range.
    #[error("invalid scenario: `{key}` {message}")]
    Invalid {
        /// The key (dotted path) of the bad value.
        key: String,
        /// What is wrong with it.
        message: String,
    },
}

fn invalid(key: impl Into<String>, message: impl Into<String>) -> ScenarioError {
    ScenarioError::Invalid {
        key: key.into(),
        message: message.into(),
    }
}

/// The largest magnitude of any number in a scenario (lengths in m, speeds in m/s, durations
/// in s, angles in degrees). See [`Scenario::validate`].
pub const MAX_SCENARIO_MAGNITUDE: f64 = 1e6;

/// The first key of the `kind`-selected sections (`[road]`, `[desired_speed]`,
/// `[[constraints]]`) whose value is not a number: every key there but `kind` is one. `None`
/// when the text is not TOML or every such value is a number.
fn wrong_typed_key(text: &str) -> Option<ScenarioError> {
    let root: toml::Table = toml::from_str(text).ok()?;
    let mut sections: Vec<(String, &toml::Table)> = Vec::new();
    for name in ["road", "desired_speed"] {
        if let Some(toml::Value::Table(t)) = root.get(name) {
            sections.push((name.to_string(), t));
        }
    }
    if let Some(toml::Value::Array(list)) = root.get("constraints") {
        for (i, c) in list.iter().enumerate() {
            if let toml::Value::Table(t) = c {
                sections.push((format!("constraints[{i}]"), t));
            }
        }
    }
    for (section, table) in sections {
        for (key, value) in table {
            let wrong = match key.as_str() {
                "kind" => !value.is_str(),
                _ => !(value.is_float() || value.is_integer()),
            };
            if wrong {
                return Some(ScenarioError::WrongType {
                    key: format!("{section}.{key}"),
                    expected: if key == "kind" {
                        "a string"
                    } else {
                        "a number"
                    },
                    found: value.type_str(),
                });
            }
        }
    }
    None
}

/// The road of a scenario.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum RoadSpec {
    /// A straight road along `+x` from the origin.
    Straight {
        /// Length, m.
        length_m: f64,
        /// Corridor distance to the left of the centre line, m.
        left_m: f64,
        /// Corridor distance to the right of the centre line, m.
        right_m: f64,
    },
    /// The ISO 3888-style double lane change (Falcone et al. 2007 centre line).
    DoubleLaneChange {
        /// Length along `x`, m.
        length_m: f64,
        /// Corridor distance to the left of the centre line, m.
        left_m: f64,
        /// Corridor distance to the right of the centre line, m.
        right_m: f64,
    },
    /// Straight, then a circular arc, then straight again.
    Curve {
        /// Length of each straight part, m.
        straight_m: f64,
        /// Arc radius, m.
        radius_m: f64,
        /// Turning angle of the arc, degrees (positive turns left).
        angle_deg: f64,
        /// Corridor distance to the left of the centre line, m.
        left_m: f64,
        /// Corridor distance to the right of the centre line, m.
        right_m: f64,
    },
}

/// The desired-speed profile of a scenario.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum SpeedSpec {
    /// The same desired speed everywhere.
    Constant {
        /// Desired speed, m/s.
        speed_mps: f64,
    },
    /// Cruise until a stop sign is within `detect_distance_m`, then a desired speed falling
    /// linearly with the remaining distance to 0 at the line (paper VI-B).
    StopSign {
        /// Cruise speed, m/s.
        cruise_mps: f64,
        /// Arc length of the stop line along the road, m.
        line_s_m: f64,
        /// Distance before the line at which the sign is detected, m.
        detect_distance_m: f64,
    },
}

/// A constraint the scenario's higher-level software generates.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum ConstraintSpec {
    /// Stay behind a stop line across the road.
    StopLine {
        /// Arc length of the line along the road, m.
        s_m: f64,
    },
    /// A vehicle ahead in the lane at constant speed; keep a minimum gap behind it.
    LeadVehicle {
        /// Its arc length along the road at `t = 0`, m.
        start_s_m: f64,
        /// Its speed, m/s.
        speed_mps: f64,
        /// Minimum distance between the two vehicles' reference points, m.
        min_gap_m: f64,
    },
    /// A circular keep-out region (an obstacle), nonconvex.
    KeepOutCircle {
        /// Arc length of its centre along the road, m.
        s_m: f64,
        /// Lateral offset of its centre from the centre line, m (positive left).
        lateral_m: f64,
        /// Keep-out radius around the vehicle's reference point, m.
        radius_m: f64,
    },
}

/// Where and how fast the vehicle starts, relative to the road.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InitialState {
    /// Arc length along the road, m.
    pub s_m: f64,
    /// Lateral offset from the centre line, m (positive left).
    #[serde(default)]
    pub lateral_m: f64,
    /// Heading relative to the road, degrees.
    #[serde(default)]
    pub heading_deg: f64,
    /// Speed, m/s.
    pub speed_mps: f64,
}

/// A scenario: road, desired speed, constraints, start, duration. Load one with
/// [`Scenario::from_toml_str`] or [`Scenario::from_file`]; the paper's are in
/// `examples/scenarios/` and [`Scenario::paper`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// Short name, used in file names and tables.
    pub name: String,
    /// One line saying what it shows.
    #[serde(default)]
    pub description: String,
    /// Simulated time, s.
    pub duration_s: f64,
    /// The start.
    pub initial_state: InitialState,
    /// The road.
    pub road: RoadSpec,
    /// The desired-speed profile.
    pub desired_speed: SpeedSpec,
    /// Constraints from higher-level software.
    #[serde(default)]
    pub constraints: Vec<ConstraintSpec>,
}

const DOUBLE_LANE_CHANGE: &str =
    include_str!("../../../examples/scenarios/double_lane_change.toml");
const STOP_SIGN: &str = include_str!("../../../examples/scenarios/stop_sign.toml");
const FOLLOWING: &str = include_str!("../../../examples/scenarios/following.toml");
const OBSTACLE: &str = include_str!("../../../examples/scenarios/obstacle.toml");

impl Scenario {
    /// Parses and validates a scenario from TOML text.
    ///
    /// # Errors
    /// [`ScenarioError::Parse`] (naming the key and line) or [`ScenarioError::Invalid`].
    pub fn from_toml_str(text: &str) -> Result<Self, ScenarioError> {
        let scenario: Scenario = toml::from_str(text).map_err(|e| {
            wrong_typed_key(text).unwrap_or_else(|| ScenarioError::Parse(e.to_string()))
        })?;
        scenario.validate()?;
        Ok(scenario)
    }

    /// Reads, parses and validates a scenario file.
    ///
    /// # Errors
    /// As [`Scenario::from_toml_str`], or [`ScenarioError::Io`].
    pub fn from_file(path: &Path) -> Result<Self, ScenarioError> {
        let text = std::fs::read_to_string(path).map_err(|source| ScenarioError::Io {
            path: path.display().to_string(),
            source,
        })?;
        Self::from_toml_str(&text)
    }

    /// The paper's four scenarios (double lane change, stop sign, following, obstacle),
    /// as shipped in `examples/scenarios/`.
    pub fn paper() -> Vec<Scenario> {
        [DOUBLE_LANE_CHANGE, STOP_SIGN, FOLLOWING, OBSTACLE]
            .iter()
            .map(|text| {
                Self::from_toml_str(text).expect("shipped scenario files are valid (tested)")
            })
            .collect()
    }

    /// The paper scenario called `name`, if any.
    pub fn paper_named(name: &str) -> Option<Scenario> {
        Self::paper().into_iter().find(|s| s.name == name)
    }

    /// Checks every value's range. Every number must also be at most
    /// [`MAX_SCENARIO_MAGNITUDE`] in magnitude (m, m/s, s, degrees): a finite but huge value
    /// (an obstacle 1e191 m away) would make the constraints the world generates overflow.
    ///
    /// # Errors
    /// [`ScenarioError::Invalid`] naming the key.
    pub fn validate(&self) -> Result<(), ScenarioError> {
        let bounded = |key: &str, v: f64| {
            if v.abs() <= MAX_SCENARIO_MAGNITUDE {
                Ok(())
            } else {
                Err(invalid(
                    key,
                    format!("must be a finite number of magnitude at most {MAX_SCENARIO_MAGNITUDE:e}, got {v}"),
                ))
            }
        };
        let positive = |key: &str, v: f64| {
            bounded(key, v)?;
            if v > 0.0 {
                Ok(())
            } else {
                Err(invalid(key, format!("must be a positive number, got {v}")))
            }
        };
        let non_negative = |key: &str, v: f64| {
            bounded(key, v)?;
            if v >= 0.0 {
                Ok(())
            } else {
                Err(invalid(
                    key,
                    format!("must be a non-negative number, got {v}"),
                ))
            }
        };
        let finite = |key: &str, v: f64| bounded(key, v);
        if self.name.trim().is_empty()
            || !self
                .name
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_')
        {
            return Err(invalid(
                "name",
                "must be non-empty ASCII letters, digits, '-' or '_'",
            ));
        }
        positive("duration_s", self.duration_s)?;
        if self.duration_s > 3600.0 {
            return Err(invalid("duration_s", "must be at most 3600 s"));
        }
        let i = &self.initial_state;
        finite("initial_state.s_m", i.s_m)?;
        finite("initial_state.lateral_m", i.lateral_m)?;
        finite("initial_state.heading_deg", i.heading_deg)?;
        non_negative("initial_state.speed_mps", i.speed_mps)?;
        match self.road {
            RoadSpec::Straight {
                length_m,
                left_m,
                right_m,
            }
            | RoadSpec::DoubleLaneChange {
                length_m,
                left_m,
                right_m,
            } => {
                positive("road.length_m", length_m)?;
                if length_m > 100_000.0 {
                    return Err(invalid("road.length_m", "must be at most 100 km"));
                }
                non_negative("road.left_m", left_m)?;
                non_negative("road.right_m", right_m)?;
                positive("road.left_m + road.right_m", left_m + right_m)?;
            }
            RoadSpec::Curve {
                straight_m,
                radius_m,
                angle_deg,
                left_m,
                right_m,
            } => {
                non_negative("road.straight_m", straight_m)?;
                positive("road.radius_m", radius_m)?;
                finite("road.angle_deg", angle_deg)?;
                if angle_deg.abs() > 360.0 || angle_deg == 0.0 {
                    return Err(invalid(
                        "road.angle_deg",
                        "must be non-zero and within ±360",
                    ));
                }
                if straight_m > 100_000.0 || radius_m > 100_000.0 {
                    return Err(invalid("road", "must be at most 100 km long"));
                }
                non_negative("road.left_m", left_m)?;
                non_negative("road.right_m", right_m)?;
                positive("road.left_m + road.right_m", left_m + right_m)?;
                if left_m >= radius_m && angle_deg > 0.0 || right_m >= radius_m && angle_deg < 0.0 {
                    return Err(invalid(
                        "road.radius_m",
                        "must exceed the corridor width on the inside of the curve",
                    ));
                }
            }
        }
        match self.desired_speed {
            SpeedSpec::Constant { speed_mps } => {
                non_negative("desired_speed.speed_mps", speed_mps)?
            }
            SpeedSpec::StopSign {
                cruise_mps,
                line_s_m,
                detect_distance_m,
            } => {
                non_negative("desired_speed.cruise_mps", cruise_mps)?;
                finite("desired_speed.line_s_m", line_s_m)?;
                positive("desired_speed.detect_distance_m", detect_distance_m)?;
            }
        }
        for (n, c) in self.constraints.iter().enumerate() {
            let key = |field: &str| format!("constraints[{n}].{field}");
            match *c {
                ConstraintSpec::StopLine { s_m } => finite(&key("s_m"), s_m)?,
                ConstraintSpec::LeadVehicle {
                    start_s_m,
                    speed_mps,
                    min_gap_m,
                } => {
                    finite(&key("start_s_m"), start_s_m)?;
                    non_negative(&key("speed_mps"), speed_mps)?;
                    positive(&key("min_gap_m"), min_gap_m)?;
                }
                ConstraintSpec::KeepOutCircle {
                    s_m,
                    lateral_m,
                    radius_m,
                } => {
                    finite(&key("s_m"), s_m)?;
                    finite(&key("lateral_m"), lateral_m)?;
                    positive(&key("radius_m"), radius_m)?;
                }
            }
        }
        Ok(())
    }

    /// Builds the road and the rest of the scenario's world.
    ///
    /// # Errors
    /// [`ScenarioError::Invalid`] if the road geometry cannot be built.
    pub fn world(&self) -> Result<World, ScenarioError> {
        self.validate()?;
        let road = match self.road {
            RoadSpec::Straight {
                length_m,
                left_m,
                right_m,
            } => Road::straight(0.0, 0.0, 0.0, length_m, left_m, right_m),
            RoadSpec::DoubleLaneChange {
                length_m,
                left_m,
                right_m,
            } => Road::double_lane_change(length_m, left_m, right_m),
            RoadSpec::Curve {
                straight_m,
                radius_m,
                angle_deg,
                left_m,
                right_m,
            } => Road::curve(
                straight_m,
                radius_m,
                angle_deg.to_radians(),
                left_m,
                right_m,
            ),
        }
        .ok_or_else(|| invalid("road", "geometry could not be built"))?;
        Ok(World {
            scenario: self.clone(),
            road,
        })
    }
}

/// A scenario with its road built: the higher-level software of the simulation.
#[derive(Clone, Debug)]
pub struct World {
    /// The scenario.
    pub scenario: Scenario,
    /// Its road (also its driveable corridor).
    pub road: Road,
}

/// A keep-out circle in world coordinates.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Circle {
    /// Centre `x`, m.
    pub x: f64,
    /// Centre `y`, m.
    pub y: f64,
    /// Radius, m.
    pub radius: f64,
}

impl World {
    /// The initial state in world coordinates.
    pub fn initial_state(&self) -> State {
        let i = &self.scenario.initial_state;
        let p = self.road.at(i.s_m);
        let (sn, cs) = p.heading.sin_cos();
        State::new(
            p.x - sn * i.lateral_m,
            p.y + cs * i.lateral_m,
            p.heading + i.heading_deg.to_radians(),
            i.speed_mps,
        )
    }

    /// The stop line's arc length, if the scenario has one (from a constraint or the speed profile).
    pub fn stop_line_s(&self) -> Option<f64> {
        self.scenario
            .constraints
            .iter()
            .find_map(|c| match c {
                ConstraintSpec::StopLine { s_m } => Some(*s_m),
                _ => None,
            })
            .or(match self.scenario.desired_speed {
                SpeedSpec::StopSign { line_s_m, .. } => Some(line_s_m),
                SpeedSpec::Constant { .. } => None,
            })
    }

    /// Arc length of the lead vehicle at time `t` (s), if there is one, with its minimum gap.
    pub fn lead_s(&self, t: f64) -> Option<(f64, f64)> {
        self.scenario.constraints.iter().find_map(|c| match c {
            ConstraintSpec::LeadVehicle {
                start_s_m,
                speed_mps,
                min_gap_m,
            } => Some((start_s_m + speed_mps * t, *min_gap_m)),
            _ => None,
        })
    }

    /// The keep-out circles in world coordinates.
    pub fn obstacles(&self) -> Vec<Circle> {
        self.scenario
            .constraints
            .iter()
            .filter_map(|c| match *c {
                ConstraintSpec::KeepOutCircle {
                    s_m,
                    lateral_m,
                    radius_m,
                } => {
                    let p = self.road.at(s_m);
                    let (sn, cs) = p.heading.sin_cos();
                    Some(Circle {
                        x: p.x - sn * lateral_m,
                        y: p.y + cs * lateral_m,
                        radius: radius_m,
                    })
                }
                _ => None,
            })
            .collect()
    }

    /// The desired-speed callable.
    pub fn desired_speed(&self) -> ScenarioSpeed<'_> {
        ScenarioSpeed { world: self }
    }

    /// The constraint-generator callable for the control period starting at time `t` (s),
    /// for a planner whose horizon steps are `dt` s apart (step `k` is at `t + k dt`).
    pub fn constraint_generator(&self, t: f64, dt: f64) -> ScenarioConstraints<'_> {
        ScenarioConstraints { world: self, t, dt }
    }
}

/// The desired speed of a [`World`] (see [`SpeedSpec`]).
#[derive(Clone, Copy, Debug)]
pub struct ScenarioSpeed<'a> {
    world: &'a World,
}

impl DesiredSpeed for ScenarioSpeed<'_> {
    fn desired_speed(&self, x: f64, y: f64, _k: usize) -> f64 {
        match self.world.scenario.desired_speed {
            SpeedSpec::Constant { speed_mps } => speed_mps,
            SpeedSpec::StopSign {
                cruise_mps,
                line_s_m,
                detect_distance_m,
            } => {
                let remaining = line_s_m - self.world.road.project(x, y).s;
                if remaining >= detect_distance_m {
                    cruise_mps
                } else {
                    cruise_mps * remaining.max(0.0) / detect_distance_m
                }
            }
        }
    }
}

/// The constraint generator of a [`World`] at one control period.
#[derive(Clone, Copy, Debug)]
pub struct ScenarioConstraints<'a> {
    world: &'a World,
    t: f64,
    dt: f64,
}

impl ConstraintGenerator for ScenarioConstraints<'_> {
    fn constraint_generator(&self, z: &State, k: usize) -> Vec<Constraint> {
        let road = &self.world.road;
        let t_k = self.t + k as f64 * self.dt;
        self.world
            .scenario
            .constraints
            .iter()
            .map(|c| match *c {
                ConstraintSpec::StopLine { s_m } => {
                    let p = road.at(s_m);
                    Constraint::stop_line(p.x, p.y, p.heading)
                }
                ConstraintSpec::LeadVehicle {
                    start_s_m,
                    speed_mps,
                    min_gap_m,
                } => {
                    // "At least `min_gap` behind the lead, along the road", linearised at the
                    // planner's estimate `z` of the car at this step: the half-plane's normal is
                    // the road's direction at the car's projection, so moving sideways changes
                    // nothing. (A half-plane normal to the lead's own heading lets a car on the
                    // outside of a bend come closer — 7.6 m for 8 m at R = 40 m — and the
                    // planner then steered for the outside.)
                    //
                    // At a lateral offset `n` from a centre line of curvature `kappa`, a metre
                    // along the road's direction is `1 / (1 - kappa n)` metres of centre-line
                    // arc: the half-plane is the first-order expansion of the arc-length gap
                    // at the estimate, scaled by that factor `q` (without it a car on the
                    // inside of a bend may come closer in arc length, and the planner drifts
                    // to the inside).
                    let s_lead = start_s_m + speed_mps * t_k;
                    let proj = road.project(z.x, z.y);
                    let s_car = proj.s;
                    let e = road.at(s_car);
                    let q = (1.0 - road.curvature(s_car) * proj.lateral).clamp(0.5, 1.5);
                    let (sn, cs) = e.heading.sin_cos();
                    let ahead = (s_lead - s_car) * q;
                    Constraint::min_gap_behind(
                        e.x + cs * ahead,
                        e.y + sn * ahead,
                        e.heading,
                        min_gap_m * q,
                    )
                }
                ConstraintSpec::KeepOutCircle {
                    s_m,
                    lateral_m,
                    radius_m,
                } => {
                    let p = road.at(s_m);
                    let (sn, cs) = p.heading.sin_cos();
                    Constraint::keep_out_circle(
                        p.x - sn * lateral_m,
                        p.y + cs * lateral_m,
                        radius_m,
                    )
                }
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shipped_scenarios_load() {
        let all = Scenario::paper();
        let names: Vec<_> = all.iter().map(|s| s.name.as_str()).collect();
        assert_eq!(
            names,
            ["double-lane-change", "stop-sign", "following", "obstacle"]
        );
        for s in &all {
            s.world().unwrap();
        }
    }

    #[test]
    fn errors_name_the_key() {
        let base = STOP_SIGN;
        let missing = base.replace("duration_s", "# duration_s");
        let err = Scenario::from_toml_str(&missing).unwrap_err().to_string();
        assert!(err.contains("duration_s"), "{err}");
        let wrong_type = base.replace("cruise_mps = 4.0", "cruise_mps = \"fast\"");
        let err = Scenario::from_toml_str(&wrong_type)
            .unwrap_err()
            .to_string();
        assert!(err.contains("cruise_mps") || err.contains("line"), "{err}");
        let unknown = format!("{base}\nbogus = 1\n");
        assert!(Scenario::from_toml_str(&unknown)
            .unwrap_err()
            .to_string()
            .contains("bogus"));
        let negative = base.replace("cruise_mps = 4.0", "cruise_mps = -4.0");
        let err = Scenario::from_toml_str(&negative).unwrap_err();
        assert!(
            matches!(err, ScenarioError::Invalid { ref key, .. } if key == "desired_speed.cruise_mps"),
            "{err}"
        );
    }

    #[test]
    fn stop_sign_speed_ramps_down_to_the_line() {
        let world = Scenario::paper_named("stop-sign").unwrap().world().unwrap();
        let SpeedSpec::StopSign {
            cruise_mps,
            line_s_m,
            detect_distance_m,
        } = world.scenario.desired_speed
        else {
            panic!("stop-sign scenario has a stop-sign speed profile");
        };
        let v = world.desired_speed();
        let at = |s: f64| v.desired_speed(s, 0.0, 1);
        assert_eq!(at(line_s_m - detect_distance_m - 1.0), cruise_mps);
        assert!((at(line_s_m - detect_distance_m / 2.0) - cruise_mps / 2.0).abs() < 1e-9);
        assert_eq!(at(line_s_m + 1.0), 0.0);
    }

    #[test]
    fn lead_vehicle_constraint_moves_with_time() {
        let world = Scenario::paper_named("following").unwrap().world().unwrap();
        let (s0, gap) = world.lead_s(0.0).unwrap();
        let g = world.constraint_generator(2.0, 0.1);
        let c = &g.constraint_generator(&State::default(), 10)[0];
        let (s3, _) = world.lead_s(3.0).unwrap();
        // Exactly `gap` behind the lead at t = 2 + 10 * 0.1 = 3 s is on the boundary.
        assert!(c.evaluate(&State::new(s3 - gap, 0.0, 0.0, 0.0)).abs() < 1e-9);
        assert!(s3 > s0);
    }
}
