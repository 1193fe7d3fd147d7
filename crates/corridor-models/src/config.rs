//! Vehicle parameters ("vehicle-specific information" the planner is initialised with),
//! loaded from TOML and validated.
//!
//! ```toml
//! name = "paper car"            # optional, free text
//! model = "kinematic_bicycle"   # which VehicleModel the numbers are for
//!
//! [geometry]
//! l_f_m = 2.67                  # centre of mass to front axle, m
//! l_r_m = 2.10                  # centre of mass to rear axle, m
//!
//! [limits]
//! speed_min_mps = 0.0
//! speed_max_mps = 50.0
//! accel_min_mps2 = -5.0
//! accel_max_mps2 = 2.5
//! steer_max_rad = 0.7853981633974483
//! ```
//!
//! A dynamic bicycle ([`crate::DynamicBicycle`], `model = "dynamic_bicycle"`) also needs
//!
//! ```toml
//! [dynamics]
//! mass_kg = 1573.0
//! yaw_inertia_kgm2 = 2873.0
//! cornering_stiffness_front_n_per_rad = 160000.0   # per axle
//! cornering_stiffness_rear_n_per_rad = 160000.0    # per axle
//! ```
//!
//! `[limits]` may also hold the two limits the vehicle's model owns (both optional; absent
//! or `inf` = no limit):
//!
//! ```toml
//! lateral_accel_max_mps2 = 2.0     # the vehicle's own lateral limit (rollover, comfort), m/s²
//! steer_rate_max_radps = 0.5       # front-wheel steering rate, rad/s
//! ```
//!
//! and any vehicle may state on what road it drives:
//!
//! ```toml
//! [road]                           # optional
//! condition = "wet"                # free text
//! friction_coefficient = 0.5       # tyre-road peak friction mu (dimensionless)
//! ```
//!
//! The road caps the longitudinal limits at `±mu g` and the planning lateral acceleration at
//! [`FRICTION_UTILISATION`]` mu g` (see [`VehicleConfig::effective_limits`] and
//! [`VehicleConfig::lateral_accel_limit_mps2`]). The planner enforces the lateral limit as a
//! constraint on the model's lateral acceleration ([`crate::VehicleModel::lateral_accel`])
//! and the steering-rate limit as linear rows between consecutive steering angles.
//!
//! Units are in the key names. Every key except `name` and the optional sections is
//! required, unknown keys are refused (a typo must not silently fall back to a default),
//! integers are accepted where a number is expected. `[dynamics]` is required for the
//! dynamic bicycle and refused for the kinematic one. (The `[handling]` section of earlier
//! files is refused with a message naming `limits.lateral_accel_max_mps2`, where its one key
//! now lives.)

use crate::model::Limits;
use serde::{Deserialize, Serialize};
use std::path::Path;
use thiserror::Error;

/// The paper's car (Soroka & Lall, section V) as an embedded TOML preset.
pub const PAPER_CAR_TOML: &str = include_str!("../presets/paper_car.toml");
/// A mid-size sedan (dynamic bicycle, dry road) as an embedded TOML preset.
pub const SEDAN_TOML: &str = include_str!("../presets/sedan.toml");
/// The same sedan on a wet road as an embedded TOML preset.
pub const SEDAN_WET_TOML: &str = include_str!("../presets/sedan_wet.toml");
/// A two-axle heavy truck (dynamic bicycle, dry road) as an embedded TOML preset.
pub const TRUCK_TOML: &str = include_str!("../presets/truck.toml");

/// The embedded presets by name (`--vehicle NAME`), in the order of the comparisons.
pub const PRESETS: [(&str, &str); 4] = [
    ("paper-car", PAPER_CAR_TOML),
    ("sedan", SEDAN_TOML),
    ("sedan-wet", SEDAN_WET_TOML),
    ("truck", TRUCK_TOML),
];

/// Standard gravity, m/s².
pub const GRAVITY_MPS2: f64 = 9.81;

/// Share of the road's friction `mu g` the planner may use for lateral acceleration
/// (dimensionless). The rest is kept for braking while cornering (the friction circle),
/// for the linear tyre model's optimism near saturation and for estimation errors.
pub const FRICTION_UTILISATION: f64 = 0.5;

/// Why a vehicle configuration was refused. Every variant names the key (`section.key`).
#[derive(Clone, Debug, Error, PartialEq)]
#[non_exhaustive]
pub enum ConfigError {
    /// The file could not be read.
    #[error("cannot read vehicle file {path}: {message}")]
    Io {
        /// The path given.
        path: String,
        /// The operating system's message.
        message: String,
    },
    /// The text is not valid TOML.
    #[error("vehicle file is not valid TOML: {message}")]
    Parse {
        /// The TOML parser's message (with line and column).
        message: String,
    },
    /// A required key is missing.
    #[error("vehicle file: missing key `{key}`")]
    MissingKey {
        /// The key, e.g. `geometry.l_f_m`.
        key: String,
    },
    /// A key holds a value of the wrong type.
    #[error("vehicle file: key `{key}` must be {expected}, found {found}")]
    WrongType {
        /// The key.
        key: String,
        /// What was expected (`"a number"`, `"a table"`, `"a string"`).
        expected: &'static str,
        /// The TOML type found.
        found: &'static str,
    },
    /// A key that this format does not know (often a typo).
    #[error("vehicle file: unknown key `{key}`")]
    UnknownKey {
        /// The key.
        key: String,
    },
    /// `model` names no model this crate has.
    #[error("vehicle file: key `model` is `{found}`, expected one of {expected}")]
    UnknownModel {
        /// The value found.
        found: String,
        /// The accepted values.
        expected: &'static str,
    },
    /// The file describes another model than the one being built.
    #[error("vehicle file describes model `{found}`, not `{expected}`")]
    WrongModel {
        /// The model being built.
        expected: &'static str,
        /// The model in the file.
        found: String,
    },
    /// A value is out of its range (not finite, not positive, inconsistent bounds).
    #[error("vehicle file: key `{key}` = {value} {requirement}")]
    OutOfRange {
        /// The key.
        key: String,
        /// The offending value.
        value: f64,
        /// What it must satisfy.
        requirement: String,
    },
}

/// Which vehicle model a configuration is for.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
#[non_exhaustive]
pub enum ModelKind {
    /// [`crate::KinematicBicycle`].
    KinematicBicycle,
    /// [`crate::DynamicBicycle`].
    DynamicBicycle,
}

impl ModelKind {
    /// The value of the `model` key for this model.
    pub const fn key(self) -> &'static str {
        match self {
            ModelKind::KinematicBicycle => "kinematic_bicycle",
            ModelKind::DynamicBicycle => "dynamic_bicycle",
        }
    }

    fn parse(s: &str) -> Result<Self, ConfigError> {
        match s {
            "kinematic_bicycle" => Ok(ModelKind::KinematicBicycle),
            "dynamic_bicycle" => Ok(ModelKind::DynamicBicycle),
            other => Err(ConfigError::UnknownModel {
                found: other.to_string(),
                expected: "`kinematic_bicycle`, `dynamic_bicycle`",
            }),
        }
    }
}

/// The vehicle's geometry.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Geometry {
    /// Distance from the centre of mass to the front axle, m (> 0).
    pub l_f_m: f64,
    /// Distance from the centre of mass to the rear axle, m (> 0).
    pub l_r_m: f64,
}

impl Geometry {
    /// Checks that both lengths are finite and positive.
    ///
    /// # Errors
    /// [`ConfigError::OutOfRange`] naming the key.
    pub fn validate(&self) -> Result<(), ConfigError> {
        for (key, value) in [
            ("geometry.l_f_m", self.l_f_m),
            ("geometry.l_r_m", self.l_r_m),
        ] {
            finite(key, value)?;
            if value <= 0.0 {
                return Err(out_of_range(key, value, "must be positive"));
            }
        }
        Ok(())
    }
}

/// Mass, inertia and linear tyre stiffnesses of the dynamic bicycle.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct DynamicParams {
    /// Vehicle mass, kg (> 0).
    pub mass_kg: f64,
    /// Yaw moment of inertia about the centre of mass, kg m² (> 0).
    pub yaw_inertia_kgm2: f64,
    /// Cornering stiffness of the front axle (both tyres), N/rad (> 0).
    pub cornering_stiffness_front_n_per_rad: f64,
    /// Cornering stiffness of the rear axle (both tyres), N/rad (> 0).
    pub cornering_stiffness_rear_n_per_rad: f64,
}

impl DynamicParams {
    /// Checks that every value is finite and positive.
    ///
    /// # Errors
    /// [`ConfigError::OutOfRange`] naming the key (`dynamics.…`).
    pub fn validate(&self) -> Result<(), ConfigError> {
        for (key, value) in [
            ("dynamics.mass_kg", self.mass_kg),
            ("dynamics.yaw_inertia_kgm2", self.yaw_inertia_kgm2),
            (
                "dynamics.cornering_stiffness_front_n_per_rad",
                self.cornering_stiffness_front_n_per_rad,
            ),
            (
                "dynamics.cornering_stiffness_rear_n_per_rad",
                self.cornering_stiffness_rear_n_per_rad,
            ),
        ] {
            finite(key, value)?;
            if value <= 0.0 {
                return Err(out_of_range(key, value, "must be positive"));
            }
        }
        Ok(())
    }
}

/// The road the vehicle drives on.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RoadCondition {
    /// Free text (`dry`, `wet`, …), for logs and tables.
    pub condition: String,
    /// Peak tyre-road friction coefficient `mu` (dimensionless, in (0, 1.5]).
    pub friction_coefficient: f64,
}

/// A complete vehicle configuration: which model, its geometry, its limits.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct VehicleConfig {
    /// Free-text name, for logs.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub name: Option<String>,
    /// Which model the numbers are for.
    pub model: ModelKind,
    /// Geometry.
    pub geometry: Geometry,
    /// The body's outline (`[body]`), if given: the footprint the planner keeps clear of the
    /// corridor's edges and of obstacles; without it only the reference point is known.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub body: Option<crate::Body>,
    /// Speed and actuator limits (of the vehicle; the road may lower them, see
    /// [`VehicleConfig::effective_limits`]).
    pub limits: Limits,
    /// Mass, inertia, tyres (the dynamic bicycle only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub dynamics: Option<DynamicParams>,
    /// The road condition, if stated (otherwise the limits are the vehicle's).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub road: Option<RoadCondition>,
}

impl VehicleConfig {
    /// The paper's car ([`PAPER_CAR_TOML`]).
    ///
    /// # Errors
    /// None in practice (the preset is tested); the `Result` is the parser's.
    pub fn paper_car() -> Result<Self, ConfigError> {
        Self::from_toml_str(PAPER_CAR_TOML)
    }

    /// The embedded preset called `name` (see [`PRESETS`]), or `None`.
    pub fn preset(name: &str) -> Option<Self> {
        PRESETS.iter().find(|(n, _)| *n == name).map(|(_, text)| {
            Self::from_toml_str(text).expect("embedded presets are valid (tested)")
        })
    }

    /// The names of the embedded presets.
    pub fn preset_names() -> Vec<&'static str> {
        PRESETS.iter().map(|(n, _)| *n).collect()
    }

    /// A short label: the `name` key, or the model's key.
    pub fn label(&self) -> String {
        self.name
            .clone()
            .unwrap_or_else(|| self.model.key().to_string())
    }

    /// The limits the planner must respect on this road: the vehicle's, with the
    /// longitudinal acceleration capped at `±mu g` when a road is given (a tyre cannot
    /// transmit more) and the lateral acceleration at
    /// [`VehicleConfig::lateral_accel_limit_mps2`].
    pub fn effective_limits(&self) -> Limits {
        let mut l = self.limits;
        if let Some(road) = &self.road {
            let cap = road.friction_coefficient * GRAVITY_MPS2;
            l.accel_min_mps2 = l.accel_min_mps2.max(-cap);
            l.accel_max_mps2 = l.accel_max_mps2.min(cap);
        }
        l.lateral_accel_max_mps2 = self.lateral_accel_limit_mps2();
        l
    }

    /// The lateral acceleration the planner may plan for, m/s²: the smaller of the vehicle's
    /// own limit (`limits.lateral_accel_max_mps2`) and [`FRICTION_UTILISATION`]` mu g` of the
    /// road; `None` when neither is stated (no limit).
    pub fn lateral_accel_limit_mps2(&self) -> Option<f64> {
        let own = self.limits.lateral_accel_limit();
        let road = self
            .road
            .as_ref()
            .map(|r| FRICTION_UTILISATION * r.friction_coefficient * GRAVITY_MPS2);
        match (own, road) {
            (Some(a), Some(b)) => Some(a.min(b)),
            (a, b) => a.or(b),
        }
    }

    /// Parses and validates a configuration from TOML text.
    ///
    /// # Errors
    /// [`ConfigError`] naming the first offending key.
    pub fn from_toml_str(text: &str) -> Result<Self, ConfigError> {
        let mut root: toml::Table = toml::from_str(text).map_err(|e| ConfigError::Parse {
            message: e.to_string(),
        })?;
        let name = match root.remove("name") {
            None => None,
            Some(toml::Value::String(s)) => Some(s),
            Some(other) => return Err(wrong_type("name", "a string", &other)),
        };
        let model = match root.remove("model") {
            None => return Err(missing("model")),
            Some(toml::Value::String(s)) => ModelKind::parse(&s)?,
            Some(other) => return Err(wrong_type("model", "a string", &other)),
        };
        let mut geometry = take_table(&mut root, "geometry")?;
        let mut limits = take_table(&mut root, "limits")?;
        let dynamics = take_optional_table(&mut root, "dynamics")?;
        if root.contains_key("handling") {
            return Err(ConfigError::UnknownKey {
                key: "handling (its lateral_accel_max_mps2 is now limits.lateral_accel_max_mps2)"
                    .into(),
            });
        }
        let road = take_optional_table(&mut root, "road")?;
        let body = take_optional_table(&mut root, "body")?
            .map(body_of)
            .transpose()?;
        if let Some(key) = root.keys().next() {
            return Err(ConfigError::UnknownKey { key: key.clone() });
        }
        let geometry_out = Geometry {
            l_f_m: take_number(&mut geometry, "geometry", "l_f_m")?,
            l_r_m: take_number(&mut geometry, "geometry", "l_r_m")?,
        };
        reject_rest(&geometry, "geometry")?;
        let limits_out = Limits {
            speed_min_mps: take_number(&mut limits, "limits", "speed_min_mps")?,
            speed_max_mps: take_number(&mut limits, "limits", "speed_max_mps")?,
            accel_min_mps2: take_number(&mut limits, "limits", "accel_min_mps2")?,
            accel_max_mps2: take_number(&mut limits, "limits", "accel_max_mps2")?,
            steer_max_rad: take_number(&mut limits, "limits", "steer_max_rad")?,
            lateral_accel_max_mps2: take_optional_number(
                &mut limits,
                "limits",
                "lateral_accel_max_mps2",
            )?,
            steer_rate_max_radps: take_optional_number(
                &mut limits,
                "limits",
                "steer_rate_max_radps",
            )?,
        };
        reject_rest(&limits, "limits")?;
        let dynamics = match (model, dynamics) {
            (ModelKind::DynamicBicycle, None) => return Err(missing("dynamics")),
            (ModelKind::KinematicBicycle, Some(_)) => {
                return Err(ConfigError::UnknownKey {
                    key: "dynamics (the kinematic bicycle has no mass or tyres)".into(),
                })
            }
            (_, None) => None,
            (_, Some(mut t)) => {
                let d = DynamicParams {
                    mass_kg: take_number(&mut t, "dynamics", "mass_kg")?,
                    yaw_inertia_kgm2: take_number(&mut t, "dynamics", "yaw_inertia_kgm2")?,
                    cornering_stiffness_front_n_per_rad: take_number(
                        &mut t,
                        "dynamics",
                        "cornering_stiffness_front_n_per_rad",
                    )?,
                    cornering_stiffness_rear_n_per_rad: take_number(
                        &mut t,
                        "dynamics",
                        "cornering_stiffness_rear_n_per_rad",
                    )?,
                };
                reject_rest(&t, "dynamics")?;
                Some(d)
            }
        };
        let road = match road {
            None => None,
            Some(mut t) => {
                let condition = match t.remove("condition") {
                    None => return Err(missing("road.condition")),
                    Some(toml::Value::String(s)) => s,
                    Some(other) => return Err(wrong_type("road.condition", "a string", &other)),
                };
                let r = RoadCondition {
                    condition,
                    friction_coefficient: take_number(&mut t, "road", "friction_coefficient")?,
                };
                reject_rest(&t, "road")?;
                Some(r)
            }
        };
        let config = Self {
            name,
            model,
            geometry: geometry_out,
            body,
            limits: limits_out,
            dynamics,
            road,
        };
        config.validate()?;
        Ok(config)
    }

    /// Reads, parses and validates a configuration file.
    ///
    /// # Errors
    /// [`ConfigError::Io`] if it cannot be read, else as [`VehicleConfig::from_toml_str`].
    pub fn from_file(path: impl AsRef<Path>) -> Result<Self, ConfigError> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|e| ConfigError::Io {
            path: path.display().to_string(),
            message: e.to_string(),
        })?;
        Self::from_toml_str(&text)
    }

    /// The configuration as TOML text (loads back to an equal configuration).
    ///
    /// # Errors
    /// [`ConfigError::Parse`] if a value cannot be written as TOML (not expected for a
    /// validated configuration).
    pub fn to_toml_string(&self) -> Result<String, ConfigError> {
        toml::to_string(self).map_err(|e| ConfigError::Parse {
            message: e.to_string(),
        })
    }

    /// Checks every value (finite, lengths positive, bounds consistent).
    ///
    /// # Errors
    /// [`ConfigError::OutOfRange`] naming the key.
    pub fn validate(&self) -> Result<(), ConfigError> {
        self.geometry.validate()?;
        if let Some(body) = &self.body {
            body.validate(&self.geometry)?;
        }
        validate_limits(&self.limits)?;
        match (self.model, &self.dynamics) {
            (ModelKind::DynamicBicycle, None) => return Err(missing("dynamics")),
            (ModelKind::DynamicBicycle, Some(d)) => {
                d.validate()?;
                if self.limits.speed_min_mps < 0.0 {
                    return Err(out_of_range(
                        "limits.speed_min_mps",
                        self.limits.speed_min_mps,
                        "must be >= 0 for the dynamic bicycle (its tyre model is for forward driving)",
                    ));
                }
            }
            _ => {}
        }
        if let Some(r) = &self.road {
            let mu = r.friction_coefficient;
            if !(mu.is_finite() && mu > 0.0 && mu <= 1.5) {
                return Err(out_of_range(
                    "road.friction_coefficient",
                    mu,
                    "must be in (0, 1.5]",
                ));
            }
        }
        Ok(())
    }
}

/// Checks limits: all finite, `speed_min_mps < speed_max_mps`,
/// `accel_min_mps2 <= 0 <= accel_max_mps2` with `accel_min_mps2 < accel_max_mps2` (the car
/// can hold its speed), `0 < steer_max_rad < pi/2`; the optional lateral-acceleration and
/// steering-rate limits positive (not NaN; `inf` means no limit).
///
/// # Errors
/// [`ConfigError::OutOfRange`] naming the key.
pub fn validate_limits(l: &Limits) -> Result<(), ConfigError> {
    for (key, value) in [
        ("limits.speed_min_mps", l.speed_min_mps),
        ("limits.speed_max_mps", l.speed_max_mps),
        ("limits.accel_min_mps2", l.accel_min_mps2),
        ("limits.accel_max_mps2", l.accel_max_mps2),
        ("limits.steer_max_rad", l.steer_max_rad),
    ] {
        finite(key, value)?;
    }
    if l.speed_max_mps <= l.speed_min_mps {
        return Err(out_of_range(
            "limits.speed_max_mps",
            l.speed_max_mps,
            &format!("must exceed limits.speed_min_mps ({})", l.speed_min_mps),
        ));
    }
    if l.accel_min_mps2 > 0.0 {
        return Err(out_of_range(
            "limits.accel_min_mps2",
            l.accel_min_mps2,
            "must be <= 0 (the car must be able to hold its speed)",
        ));
    }
    if l.accel_max_mps2 < 0.0 || l.accel_max_mps2 <= l.accel_min_mps2 {
        return Err(out_of_range(
            "limits.accel_max_mps2",
            l.accel_max_mps2,
            &format!(
                "must be >= 0 and exceed limits.accel_min_mps2 ({})",
                l.accel_min_mps2
            ),
        ));
    }
    if !(l.steer_max_rad > 0.0 && l.steer_max_rad < std::f64::consts::FRAC_PI_2) {
        return Err(out_of_range(
            "limits.steer_max_rad",
            l.steer_max_rad,
            "must be in (0, pi/2)",
        ));
    }
    for (key, value) in [
        ("limits.lateral_accel_max_mps2", l.lateral_accel_max_mps2),
        ("limits.steer_rate_max_radps", l.steer_rate_max_radps),
    ] {
        if let Some(v) = value {
            if v.is_nan() || v <= 0.0 {
                return Err(out_of_range(
                    key,
                    v,
                    "must be positive (or inf / absent for no limit)",
                ));
            }
        }
    }
    Ok(())
}

fn finite(key: &str, value: f64) -> Result<(), ConfigError> {
    if value.is_finite() {
        Ok(())
    } else {
        Err(out_of_range(key, value, "must be finite"))
    }
}

/// The `[body]` table.
fn body_of(mut t: toml::Table) -> Result<crate::Body, ConfigError> {
    let body = crate::Body {
        width_m: take_number(&mut t, "body", "width_m")?,
        front_m: take_number(&mut t, "body", "front_m")?,
        rear_m: take_number(&mut t, "body", "rear_m")?,
    };
    reject_rest(&t, "body")?;
    Ok(body)
}

fn out_of_range(key: &str, value: f64, requirement: &str) -> ConfigError {
    ConfigError::OutOfRange {
        key: key.to_string(),
        value,
        requirement: requirement.to_string(),
    }
}

fn missing(key: &str) -> ConfigError {
    ConfigError::MissingKey {
        key: key.to_string(),
    }
}

fn wrong_type(key: &str, expected: &'static str, found: &toml::Value) -> ConfigError {
    ConfigError::WrongType {
        key: key.to_string(),
        expected,
        found: found.type_str(),
    }
}

fn take_table(root: &mut toml::Table, key: &str) -> Result<toml::Table, ConfigError> {
    match root.remove(key) {
        None => Err(missing(key)),
        Some(toml::Value::Table(t)) => Ok(t),
        Some(other) => Err(wrong_type(key, "a table", &other)),
    }
}

fn take_optional_table(
    root: &mut toml::Table,
    key: &str,
) -> Result<Option<toml::Table>, ConfigError> {
    match root.remove(key) {
        None => Ok(None),
        Some(toml::Value::Table(t)) => Ok(Some(t)),
        Some(other) => Err(wrong_type(key, "a table", &other)),
    }
}

fn take_number(table: &mut toml::Table, section: &str, key: &str) -> Result<f64, ConfigError> {
    let full = format!("{section}.{key}");
    match table.remove(key) {
        None => Err(missing(&full)),
        Some(toml::Value::Float(f)) => Ok(f),
        // Integers are accepted where a number is expected (`speed_max_mps = 50`).
        Some(toml::Value::Integer(i)) => Ok(i as f64),
        Some(other) => Err(wrong_type(&full, "a number", &other)),
    }
}

fn take_optional_number(
    table: &mut toml::Table,
    section: &str,
    key: &str,
) -> Result<Option<f64>, ConfigError> {
    if table.contains_key(key) {
        take_number(table, section, key).map(Some)
    } else {
        Ok(None)
    }
}

fn reject_rest(table: &toml::Table, section: &str) -> Result<(), ConfigError> {
    match table.keys().next() {
        Some(key) => Err(ConfigError::UnknownKey {
            key: format!("{section}.{key}"),
        }),
        None => Ok(()),
    }
}
