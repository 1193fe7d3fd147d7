//! Scenarios as data (TOML), and the higher-level software they stand for: a scenario turns
//! into the three callables of the paper's API at every control period.

use crate::output::human_number;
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

/// The keys holding a number in the `kind`-selected sections, over all their kinds.
const NUMERIC_KEYS: [&str; 16] = [
    "point_mass_radius_m",
    "point_mass_min_gap_m",
    "length_m",
    "left_m",
    "right_m",
    "straight_m",
    "radius_m",
    "angle_deg",
    "speed_mps",
    "cruise_mps",
    "line_s_m",
    "detect_distance_m",
    "s_m",
    "start_s_m",
    "min_gap_m",
    "lateral_m",
];

/// The longest excerpt of the offending text a TOML parse error quotes, in characters per
/// line: the parser echoes the whole line, and a 100 MB one-line file would be echoed whole.
pub const MAX_ERROR_LINE_CHARS: usize = 200;

/// The parser's message with every line cut to [`MAX_ERROR_LINE_CHARS`] (and at most 20
/// lines).
fn truncated_parse_error(message: &str) -> String {
    let mut out: Vec<String> = message
        .lines()
        .take(20)
        .map(|line| {
            if line.chars().count() > MAX_ERROR_LINE_CHARS {
                let cut: String = line.chars().take(MAX_ERROR_LINE_CHARS).collect();
                format!("{cut}… (line cut at {MAX_ERROR_LINE_CHARS} characters)")
            } else {
                line.to_string()
            }
        })
        .collect();
    if message.lines().count() > 20 {
        out.push("…".into());
    }
    out.join("\n")
}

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
                // An unknown key (or one that is not a number, `speed_changes`) is left to
                // the parser, which reports it as unknown (or checks its own type).
                k if !NUMERIC_KEYS.contains(&k) => false,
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
    /// A vehicle ahead in the lane; keep a minimum gap behind it. It drives at `speed_mps`
    /// unless `speed_changes` say otherwise (see [`lead_motion`]). The constraint generator
    /// predicts it from its position, speed and acceleration at the start of each control
    /// period, as a tracker would hand them over ([`LeadKinematics::predicted_s`]: a braking
    /// lead keeps braking to rest, any other keeps its speed), so a speed change is seen when
    /// it happens, not before; for a lead without speed changes the prediction is exact.
    LeadVehicle {
        /// Its arc length along the road at `t = 0`, m.
        start_s_m: f64,
        /// Its speed at `t = 0`, m/s.
        speed_mps: f64,
        /// Minimum distance behind the lead's position (taken as its rear bumper), m: from
        /// the ego vehicle's front bumper when the planner keeps its body in place
        /// ([`corridor_planner::Footprint::Body`]), from its reference point otherwise (the
        /// paper's convention, unless `point_mass_min_gap_m` says otherwise).
        min_gap_m: f64,
        /// The gap a planner that keeps only its reference point behind the lead is given, m:
        /// `min_gap_m` plus the ego vehicle's front overhang, as the paper's convention
        /// (between the vehicles' reference points) needs. Default: `min_gap_m`.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        point_mass_min_gap_m: Option<f64>,
        /// Speed changes in the order they start (default: none, constant speed).
        #[serde(default, skip_serializing_if = "Vec::is_empty")]
        speed_changes: Vec<LeadSpeedChange>,
    },
    /// A circular keep-out region (an obstacle), nonconvex.
    KeepOutCircle {
        /// Arc length of its centre along the road, m.
        s_m: f64,
        /// Lateral offset of its centre from the centre line, m (positive left).
        lateral_m: f64,
        /// The obstacle's own radius, m: what a planner that keeps its body clear is given.
        radius_m: f64,
        /// The radius a planner that keeps only its reference point clear is given, m: the
        /// obstacle grown by the vehicle's half width and a margin, as the paper's scenarios
        /// do (higher-level software then has to know the vehicle). Default: `radius_m`.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        point_mass_radius_m: Option<f64>,
    },
}

/// One speed change of a lead vehicle: from `start_t_s` on, its speed moves linearly towards
/// `speed_mps` at `accel_mps2` (braking or accelerating, whichever is needed) and then stays
/// there. A change that starts before the previous one has reached its speed takes over from
/// the speed reached by then.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LeadSpeedChange {
    /// When the change starts, s from the start of the run (not before the previous change).
    pub start_t_s: f64,
    /// The speed it ends at, m/s (≥ 0; 0 stops the lead).
    pub speed_mps: f64,
    /// Magnitude of the acceleration (or deceleration) during the change, m/s² (> 0).
    pub accel_mps2: f64,
}

/// Arc length (m) and speed (m/s) at time `t` (s, ≥ 0) of a lead vehicle that starts at
/// `start_s_m` with `speed_mps` and then follows `changes` (see [`LeadSpeedChange`]).
/// Piecewise exact (constant speed, then constant acceleration until the target speed).
pub fn lead_motion(
    start_s_m: f64,
    speed_mps: f64,
    changes: &[LeadSpeedChange],
    t: f64,
) -> (f64, f64) {
    let k = lead_kinematics(start_s_m, speed_mps, changes, t);
    (k.s_m, k.speed_mps)
}

/// Where a lead vehicle is, how fast it goes and how it accelerates at one moment.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LeadKinematics {
    /// Arc length along the road, m.
    pub s_m: f64,
    /// Speed, m/s.
    pub speed_mps: f64,
    /// Acceleration (negative: braking), m/s²; 0 between speed changes.
    pub accel_mps2: f64,
}

impl LeadKinematics {
    /// Where the lead is predicted `tau` seconds later (s, ≥ 0) by a tracker that measures its
    /// position, speed and acceleration: a braking lead keeps braking until it stops, any other
    /// is held at its speed (an accelerating lead is not assumed to keep accelerating). Both
    /// choices err towards a shorter gap.
    pub fn predicted_s(&self, tau: f64) -> f64 {
        let tau = tau.max(0.0);
        if self.accel_mps2 >= 0.0 {
            return self.s_m + self.speed_mps * tau;
        }
        let b = -self.accel_mps2;
        let tau = tau.min(self.speed_mps / b);
        self.s_m + self.speed_mps * tau - 0.5 * b * tau * tau
    }
}

/// The lead's [`LeadKinematics`] at time `t` (s, ≥ 0); the arguments as for [`lead_motion`].
pub fn lead_kinematics(
    start_s_m: f64,
    speed_mps: f64,
    changes: &[LeadSpeedChange],
    t: f64,
) -> LeadKinematics {
    // Advance from `now` by `dt` while ramping towards `target` at `a` (a = 0 or
    // target = v: constant speed); the acceleration is the one at the end of the interval.
    fn advance(k: LeadKinematics, target: f64, a: f64, dt: f64) -> LeadKinematics {
        let (s, v) = (k.s_m, k.speed_mps);
        let dv = target - v;
        if dt <= 0.0 || a <= 0.0 || dv == 0.0 {
            let accel = if dt <= 0.0 { k.accel_mps2 } else { 0.0 };
            return LeadKinematics {
                s_m: s + v * dt.max(0.0),
                speed_mps: v,
                accel_mps2: accel,
            };
        }
        let ramp = dv.abs() / a;
        let acc = a * dv.signum();
        if dt < ramp {
            LeadKinematics {
                s_m: s + v * dt + 0.5 * acc * dt * dt,
                speed_mps: v + acc * dt,
                accel_mps2: acc,
            }
        } else {
            LeadKinematics {
                s_m: s + v * ramp + 0.5 * acc * ramp * ramp + target * (dt - ramp),
                speed_mps: target,
                accel_mps2: 0.0,
            }
        }
    }
    let mut k = LeadKinematics {
        s_m: start_s_m,
        speed_mps,
        accel_mps2: 0.0,
    };
    let (mut now, mut target, mut a) = (0.0, speed_mps, 0.0);
    for c in changes {
        if c.start_t_s >= t {
            break;
        }
        let start = c.start_t_s.max(now);
        k = advance(k, target, a, start - now);
        now = start;
        target = c.speed_mps;
        a = c.accel_mps2;
    }
    advance(k, target, a, t - now)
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
/// [`Scenario::from_toml_str`] or [`Scenario::from_file`]; the paper's are [`Scenario::paper`],
/// compiled in from this crate's `scenarios/` (the repository's `examples/scenarios/` holds the
/// same files).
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

const DOUBLE_LANE_CHANGE: &str = include_str!("../scenarios/double_lane_change.toml");
const STOP_SIGN: &str = include_str!("../scenarios/stop_sign.toml");
const FOLLOWING: &str = include_str!("../scenarios/following.toml");
const OBSTACLE: &str = include_str!("../scenarios/obstacle.toml");
const TIGHT_BEND: &str = include_str!("../scenarios/tight_bend.toml");
const UNREACHABLE_SPEED: [&str; 5] = [
    include_str!("../scenarios/lead_brakes_to_crawl.toml"),
    include_str!("../scenarios/lead_stop_and_go.toml"),
    include_str!("../scenarios/slow_lead.toml"),
    include_str!("../scenarios/slow_lead_curve.toml"),
    include_str!("../scenarios/lead_brakes_curve.toml"),
];

impl Scenario {
    /// Parses and validates a scenario from TOML text.
    ///
    /// # Errors
    /// [`ScenarioError::Parse`] (naming the key and line) or [`ScenarioError::Invalid`].
    pub fn from_toml_str(text: &str) -> Result<Self, ScenarioError> {
        let scenario: Scenario = toml::from_str(text).map_err(|e| {
            wrong_typed_key(text)
                .unwrap_or_else(|| ScenarioError::Parse(truncated_parse_error(&e.to_string())))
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
    /// as shipped in `scenarios/` (and `examples/scenarios/`).
    pub fn paper() -> Vec<Scenario> {
        [DOUBLE_LANE_CHANGE, STOP_SIGN, FOLLOWING, OBSTACLE]
            .iter()
            .map(|text| {
                Self::from_toml_str(text).expect("shipped scenario files are valid (tested)")
            })
            .collect()
    }

    /// Scenarios beyond the paper's where the desired speed cannot be reached (a lead that
    /// brakes to a crawl, stop-and-go, a much slower lead, both in a bend), as shipped in
    /// `scenarios/` (and `examples/scenarios/`): a careful driver brakes in its lane.
    pub fn unreachable_speed() -> Vec<Scenario> {
        UNREACHABLE_SPEED
            .iter()
            .map(|text| {
                Self::from_toml_str(text).expect("shipped scenario files are valid (tested)")
            })
            .collect()
    }

    /// A bend too tight for the road's desired speed (14 m/s into a 90° bend of radius 35 m,
    /// one 3.5 m lane), as shipped in `scenarios/` (and `examples/scenarios/`): a vehicle with a
    /// lateral limit slows before it, a long one keeps its whole body in the lane.
    pub fn tight_bend() -> Scenario {
        Self::from_toml_str(TIGHT_BEND).expect("shipped scenario files are valid (tested)")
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
                    format!(
                        "must be a finite number of magnitude at most {MAX_SCENARIO_MAGNITUDE:e}, got {}",
                        human_number(v)
                    ),
                ))
            }
        };
        let positive = |key: &str, v: f64| {
            bounded(key, v)?;
            if v > 0.0 {
                Ok(())
            } else {
                Err(invalid(
                    key,
                    format!("must be a positive number, got {}", human_number(v)),
                ))
            }
        };
        let non_negative = |key: &str, v: f64| {
            bounded(key, v)?;
            if v >= 0.0 {
                Ok(())
            } else {
                Err(invalid(
                    key,
                    format!("must be a non-negative number, got {}", human_number(v)),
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
                    point_mass_min_gap_m,
                    ref speed_changes,
                } => {
                    finite(&key("start_s_m"), start_s_m)?;
                    non_negative(&key("speed_mps"), speed_mps)?;
                    positive(&key("min_gap_m"), min_gap_m)?;
                    if let Some(g) = point_mass_min_gap_m {
                        positive(&key("point_mass_min_gap_m"), g)?;
                    }
                    let mut previous = 0.0;
                    for (j, change) in speed_changes.iter().enumerate() {
                        let key = |field: &str| key(&format!("speed_changes[{j}].{field}"));
                        non_negative(&key("start_t_s"), change.start_t_s)?;
                        if change.start_t_s < previous {
                            return Err(invalid(
                                key("start_t_s"),
                                format!(
                                    "must not be before the previous change ({previous} s), got {}",
                                    change.start_t_s
                                ),
                            ));
                        }
                        previous = change.start_t_s;
                        non_negative(&key("speed_mps"), change.speed_mps)?;
                        positive(&key("accel_mps2"), change.accel_mps2)?;
                    }
                }
                ConstraintSpec::KeepOutCircle {
                    s_m,
                    lateral_m,
                    radius_m,
                    point_mass_radius_m,
                } => {
                    finite(&key("s_m"), s_m)?;
                    finite(&key("lateral_m"), lateral_m)?;
                    positive(&key("radius_m"), radius_m)?;
                    if let Some(r) = point_mass_radius_m {
                        positive(&key("point_mass_radius_m"), r)?;
                        if r < radius_m {
                            return Err(invalid(
                                key("point_mass_radius_m"),
                                format!(
                                    "is {} m, smaller than the obstacle itself (radius_m = {} m)",
                                    human_number(r),
                                    human_number(radius_m)
                                ),
                            ));
                        }
                    }
                }
            }
        }
        self.check_start()
    }

    /// The road's length along its centre line, m, and the keys it comes from.
    fn road_length(&self) -> (f64, &'static str) {
        match self.road {
            RoadSpec::Straight { length_m, .. } | RoadSpec::DoubleLaneChange { length_m, .. } => {
                (length_m, "road.length_m")
            }
            RoadSpec::Curve {
                straight_m,
                radius_m,
                angle_deg,
                ..
            } => (
                2.0 * straight_m + radius_m * angle_deg.abs().to_radians(),
                "road.straight_m, road.radius_m, road.angle_deg",
            ),
        }
    }

    /// Refuses a start that cannot be meant: off the road's ends (the road would be
    /// extrapolated), inside a keep-out circle, on or past a stop line, level with or ahead
    /// of the lead car. Each message names the keys on both sides of the relation.
    fn check_start(&self) -> Result<(), ScenarioError> {
        let i = &self.initial_state;
        let (length, from) = self.road_length();
        if i.s_m < 0.0 || i.s_m > length {
            return Err(invalid(
                "initial_state.s_m",
                format!(
                    "is {} m, off the road, which runs from 0 to {} m ({from}): the road \
                     would be extrapolated",
                    human_number(i.s_m),
                    human_number(length)
                ),
            ));
        }
        for (n, c) in self.constraints.iter().enumerate() {
            let start = format!(
                "the start (initial_state.s_m = {} m, initial_state.lateral_m = {} m)",
                human_number(i.s_m),
                human_number(i.lateral_m)
            );
            match *c {
                ConstraintSpec::StopLine { s_m } if s_m <= i.s_m => {
                    return Err(invalid(
                        format!("constraints[{n}].s_m"),
                        format!(
                            "puts the stop line at {} m, at or behind {start}: the car could \
                             never satisfy it",
                            human_number(s_m)
                        ),
                    ));
                }
                ConstraintSpec::KeepOutCircle {
                    s_m,
                    lateral_m,
                    radius_m,
                    ..
                } if (s_m - i.s_m).hypot(lateral_m - i.lateral_m) < radius_m => {
                    return Err(invalid(
                        format!("constraints[{n}]"),
                        format!("is a keep-out circle that covers {start}"),
                    ));
                }
                ConstraintSpec::LeadVehicle { start_s_m, .. } if start_s_m <= i.s_m => {
                    return Err(invalid(
                        format!("constraints[{n}].start_s_m"),
                        format!(
                            "puts the lead car at {} m, level with or behind {start}",
                            human_number(start_s_m)
                        ),
                    ));
                }
                _ => {}
            }
        }
        Ok(())
    }

    /// What is odd but may be meant, one sentence each: a start outside the corridor, a lead
    /// car closer than its gap, a stop sign whose line is at or behind the start.
    pub fn warnings(&self) -> Vec<String> {
        let i = &self.initial_state;
        let mut out = Vec::new();
        let (left, right) = match self.road {
            RoadSpec::Straight {
                left_m, right_m, ..
            }
            | RoadSpec::DoubleLaneChange {
                left_m, right_m, ..
            }
            | RoadSpec::Curve {
                left_m, right_m, ..
            } => (left_m, right_m),
        };
        if i.lateral_m > left || i.lateral_m < -right {
            out.push(format!(
                "the start (initial_state.lateral_m = {} m) is outside the corridor ({} m left, \
                 {} m right): the first plans lead back into it",
                human_number(i.lateral_m),
                human_number(left),
                human_number(right)
            ));
        }
        if let SpeedSpec::StopSign { line_s_m, .. } = self.desired_speed {
            if line_s_m <= i.s_m {
                out.push(format!(
                    "desired_speed.line_s_m = {} m is at or behind the start (initial_state.s_m \
                     = {} m): the desired speed is 0 from the start",
                    human_number(line_s_m),
                    human_number(i.s_m)
                ));
            }
        }
        for (n, c) in self.constraints.iter().enumerate() {
            if let ConstraintSpec::LeadVehicle {
                start_s_m,
                min_gap_m,
                ..
            } = *c
            {
                if start_s_m - i.s_m < min_gap_m {
                    out.push(format!(
                        "constraints[{n}]: the lead car starts {} m ahead, closer than its \
                         min_gap_m = {} m: the first steps cannot keep the gap",
                        human_number(start_s_m - i.s_m),
                        human_number(min_gap_m)
                    ));
                }
            }
        }
        out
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

    /// Arc length of the lead vehicle at time `t` (s), if there is one, with its minimum gap
    /// for a planner that keeps only its reference point behind it ([`ObstacleSizes::PointMass`]).
    pub fn lead_s(&self, t: f64) -> Option<(f64, f64)> {
        self.lead_at(t).map(|(s, _, gap)| (s, gap))
    }

    /// Arc length (m) and speed (m/s) of the lead vehicle at time `t` (s), if there is one,
    /// with its minimum gap (m) for a planner that keeps only its reference point behind it
    /// ([`lead_motion`]; [`World::lead_at_sized`] for the other convention).
    pub fn lead_at(&self, t: f64) -> Option<(f64, f64, f64)> {
        self.lead_at_sized(t, ObstacleSizes::PointMass)
    }

    /// [`World::lead_at`] with the minimum gap of the convention `sizes`.
    pub fn lead_at_sized(&self, t: f64, sizes: ObstacleSizes) -> Option<(f64, f64, f64)> {
        self.scenario.constraints.iter().find_map(|c| match c {
            ConstraintSpec::LeadVehicle {
                start_s_m,
                speed_mps,
                min_gap_m,
                point_mass_min_gap_m,
                speed_changes,
            } => {
                let gap = sizes.pick(*min_gap_m, *point_mass_min_gap_m);
                if speed_changes.is_empty() {
                    // The constant-speed formula as before (bit for bit).
                    Some((start_s_m + speed_mps * t, *speed_mps, gap))
                } else {
                    let (s, v) = lead_motion(*start_s_m, *speed_mps, speed_changes, t);
                    Some((s, v, gap))
                }
            }
            _ => None,
        })
    }

    /// The keep-out circles in world coordinates, each with the obstacle's own radius.
    pub fn obstacles(&self) -> Vec<Circle> {
        self.obstacles_sized(ObstacleSizes::Own)
    }

    /// The keep-out circles in world coordinates, sized by `sizes`.
    pub fn obstacles_sized(&self, sizes: ObstacleSizes) -> Vec<Circle> {
        self.scenario
            .constraints
            .iter()
            .filter_map(|c| match *c {
                ConstraintSpec::KeepOutCircle {
                    s_m,
                    lateral_m,
                    radius_m,
                    point_mass_radius_m,
                } => {
                    let p = self.road.at(s_m);
                    let (sn, cs) = p.heading.sin_cos();
                    let radius = sizes.pick(radius_m, point_mass_radius_m);
                    Some(Circle {
                        x: p.x - sn * lateral_m,
                        y: p.y + cs * lateral_m,
                        radius,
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
    /// for a planner whose horizon steps are `dt` s apart (step `k` is at `t + k dt`), giving
    /// obstacles their own size ([`ScenarioConstraints::sized`] for the paper's convention).
    pub fn constraint_generator(&self, t: f64, dt: f64) -> ScenarioConstraints<'_> {
        ScenarioConstraints {
            world: self,
            t,
            steps: StepTimes::Uniform { dt },
            sizes: ObstacleSizes::Own,
        }
    }

    /// The constraint-generator callable for the control period starting at time `t` (s),
    /// for a planner whose horizon steps are at `times` (`t_0 = 0, …, t_N` s from `t`, e.g. a
    /// non-uniform grid; step `k` is at `t + times[k]`, a step beyond the list at its last).
    pub fn constraint_generator_on_grid<'a>(
        &'a self,
        t: f64,
        times: &'a [f64],
    ) -> ScenarioConstraints<'a> {
        ScenarioConstraints {
            world: self,
            t,
            steps: StepTimes::Grid(times),
            sizes: ObstacleSizes::Own,
        }
    }
}

/// How the scenario's higher-level software sizes keep-out circles for the planner.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ObstacleSizes {
    /// Their own size (`radius_m`): for a planner that keeps its body clear of them.
    #[default]
    Own,
    /// Grown for a planner that keeps only its reference point clear (`point_mass_radius_m`):
    /// the paper's convention.
    PointMass,
}

impl ObstacleSizes {
    /// The sizes a planner expects: its own size when it has a body outline
    /// ([`corridor_planner::TrajectoryPlanner::outline`]), else grown for its reference point.
    pub fn for_outline(has_outline: bool) -> Self {
        if has_outline {
            ObstacleSizes::Own
        } else {
            ObstacleSizes::PointMass
        }
    }

    /// The size of this convention from a scenario's own size and its optional point-mass
    /// one (which defaults to the own size).
    fn pick(self, own: f64, point_mass: Option<f64>) -> f64 {
        match self {
            ObstacleSizes::Own => own,
            ObstacleSizes::PointMass => point_mass.unwrap_or(own),
        }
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

/// When a planner's horizon steps are, from the control period's start.
#[derive(Clone, Copy, Debug)]
enum StepTimes<'a> {
    /// Step `k` at `k dt` (s).
    Uniform { dt: f64 },
    /// Step `k` at `times[k]` (s); a step beyond the list at its last.
    Grid(&'a [f64]),
}

impl StepTimes<'_> {
    /// Step `k`'s time from the period's start, s.
    fn time(self, k: usize) -> f64 {
        match self {
            StepTimes::Uniform { dt } => k as f64 * dt,
            StepTimes::Grid(times) => times.get(k).or(times.last()).copied().unwrap_or(0.0),
        }
    }
}

/// The constraint generator of a [`World`] at one control period.
#[derive(Clone, Copy, Debug)]
pub struct ScenarioConstraints<'a> {
    world: &'a World,
    t: f64,
    steps: StepTimes<'a>,
    sizes: ObstacleSizes,
}

impl ScenarioConstraints<'_> {
    /// The same generator with keep-out circles sized by `sizes`.
    pub fn sized(mut self, sizes: ObstacleSizes) -> Self {
        self.sizes = sizes;
        self
    }
}

impl ConstraintGenerator for ScenarioConstraints<'_> {
    fn constraint_generator(&self, z: &State, k: usize) -> Vec<Constraint> {
        let road = &self.world.road;
        let t_k = self.t + self.steps.time(k);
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
                    point_mass_min_gap_m,
                    ref speed_changes,
                } => {
                    let min_gap_m = self.sizes.pick(min_gap_m, point_mass_min_gap_m);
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
                    let s_lead = if speed_changes.is_empty() {
                        start_s_m + speed_mps * t_k
                    } else {
                        // Predicted from the lead's state at the period's start (see
                        // `ConstraintSpec::LeadVehicle`).
                        lead_kinematics(start_s_m, speed_mps, speed_changes, self.t)
                            .predicted_s(t_k - self.t)
                    };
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
                    point_mass_radius_m,
                } => {
                    let p = road.at(s_m);
                    let (sn, cs) = p.heading.sin_cos();
                    let radius = self.sizes.pick(radius_m, point_mass_radius_m);
                    Constraint::keep_out_circle(p.x - sn * lateral_m, p.y + cs * lateral_m, radius)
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
        for sizes in [ObstacleSizes::Own, ObstacleSizes::PointMass] {
            let (s0, _, gap) = world.lead_at_sized(0.0, sizes).unwrap();
            let g = world.constraint_generator(2.0, 0.1).sized(sizes);
            let c = &g.constraint_generator(&State::default(), 10)[0];
            let (s3, _) = world.lead_s(3.0).unwrap();
            // Exactly `gap` behind the lead at t = 2 + 10 * 0.1 = 3 s is on the boundary.
            assert!(c.evaluate(&State::new(s3 - gap, 0.0, 0.0, 0.0)).abs() < 1e-9);
            assert!(s3 > s0);
        }
        // The paper's convention counts the car's front overhang in the gap.
        let own = world.lead_at_sized(0.0, ObstacleSizes::Own).unwrap().2;
        assert!((world.lead_at(0.0).unwrap().2 - own - 3.57).abs() < 1e-9);
    }

    #[test]
    fn lead_speed_changes_integrate_exactly_and_a_braking_lead_is_predicted_braking() {
        let brake = LeadSpeedChange {
            start_t_s: 1.0,
            speed_mps: 4.0,
            accel_mps2: 2.0,
        };
        let go = LeadSpeedChange {
            start_t_s: 5.0,
            speed_mps: 6.0,
            accel_mps2: 1.0,
        };
        let changes = [brake.clone(), go.clone()];
        // 10 m/s until 1 s; braking at 2 m/s² to 4 m/s until 4 s; 4 m/s until 5 s;
        // accelerating at 1 m/s² to 6 m/s until 7 s; then 6 m/s.
        let cases = [
            (0.5, 20.0 + 5.0, 10.0),
            (2.0, 20.0 + 10.0 + 10.0 - 1.0, 8.0),
            (4.0, 20.0 + 10.0 + 30.0 - 9.0, 4.0),
            (5.0, 51.0 + 4.0, 4.0),
            (7.0, 55.0 + 8.0 + 2.0, 6.0),
            (9.0, 65.0 + 12.0, 6.0),
        ];
        for (t, s, v) in cases {
            let (s_t, v_t) = lead_motion(20.0, 10.0, &changes, t);
            assert!(
                (s_t - s).abs() < 1e-12 && (v_t - v).abs() < 1e-12,
                "t {t}: {s_t} {v_t}"
            );
        }
        // Braking to a stop: the lead stays where it stopped.
        let stop = [LeadSpeedChange {
            start_t_s: 0.0,
            speed_mps: 0.0,
            accel_mps2: 5.0,
        }];
        assert_eq!(lead_motion(0.0, 10.0, &stop, 100.0), (10.0, 0.0));
        // A change starting before the previous one reached its speed takes over from the
        // speed reached: braking from 10 at 2 m/s² for 1 s (to 8), then back up at 1 m/s².
        let overlap = [
            LeadSpeedChange {
                start_t_s: 0.0,
                speed_mps: 0.0,
                accel_mps2: 2.0,
            },
            LeadSpeedChange {
                start_t_s: 1.0,
                speed_mps: 10.0,
                accel_mps2: 1.0,
            },
        ];
        let (s, v) = lead_motion(0.0, 10.0, &overlap, 2.0);
        assert!(
            (v - 9.0).abs() < 1e-12 && (s - (9.0 + 8.5)).abs() < 1e-12,
            "{s} {v}"
        );

        // Predictions: a braking lead keeps braking until it stops, an accelerating one keeps
        // its speed.
        let braking = lead_kinematics(0.0, 10.0, &stop, 1.0);
        assert_eq!(braking.accel_mps2, -5.0);
        assert!((braking.predicted_s(0.5) - (7.5 + 2.5 - 0.625)).abs() < 1e-12);
        assert!((braking.predicted_s(100.0) - 10.0).abs() < 1e-12);
        let speeding_up = lead_kinematics(20.0, 10.0, &changes, 6.0);
        assert_eq!(speeding_up.accel_mps2, 1.0);
        assert_eq!(speeding_up.predicted_s(2.0), speeding_up.s_m + 2.0 * 5.0);
        assert_eq!(lead_kinematics(20.0, 10.0, &changes, 9.0).accel_mps2, 0.0);

        // The scenario's lead: exact in `lead_at`, predicted braking by the constraint
        // generator from the period's start.
        let mut scenario = Scenario::paper_named("following").unwrap();
        let ConstraintSpec::LeadVehicle {
            start_s_m,
            speed_mps,
            ref mut speed_changes,
            ..
        } = scenario.constraints[0]
        else {
            panic!("the following scenario's first constraint is its lead");
        };
        speed_changes.push(LeadSpeedChange {
            start_t_s: 1.0,
            speed_mps: 0.0,
            accel_mps2: 1.5,
        });
        let world = scenario.world().unwrap();
        let (s2, v2, gap) = world.lead_at_sized(2.0, ObstacleSizes::Own).unwrap();
        let (s_ref, v_ref) = lead_motion(start_s_m, speed_mps, speed_changes_of(&world), 2.0);
        assert_eq!((s2, v2), (s_ref, v_ref));
        assert!(v2 < speed_mps);
        let c = &world
            .constraint_generator(2.0, 0.1)
            .constraint_generator(&State::default(), 10)[0];
        assert!(v2 > 1.5, "still braking one second later");
        let predicted = s2 + v2 * 1.0 - 0.5 * 1.5 * 1.0;
        assert!(
            c.evaluate(&State::new(predicted - gap, 0.0, 0.0, 0.0))
                .abs()
                < 1e-9
        );
        // Round trip through TOML, and out-of-order changes are refused naming the key.
        let text = toml::to_string(&scenario).unwrap();
        assert_eq!(Scenario::from_toml_str(&text).unwrap(), scenario);
        let mut bad = scenario.clone();
        if let ConstraintSpec::LeadVehicle { speed_changes, .. } = &mut bad.constraints[0] {
            speed_changes.push(LeadSpeedChange {
                start_t_s: 0.5,
                speed_mps: 3.0,
                accel_mps2: 1.0,
            });
        }
        let err = bad.validate().unwrap_err().to_string();
        assert!(
            err.contains("constraints[0].speed_changes[1].start_t_s"),
            "{err}"
        );
    }

    fn speed_changes_of(world: &World) -> &[LeadSpeedChange] {
        match &world.scenario.constraints[0] {
            ConstraintSpec::LeadVehicle { speed_changes, .. } => speed_changes,
            _ => &[],
        }
    }
}
