//! What a scenario exercises, for the figures and the summary text.

use corridor_sim::{RoadSpec, World};

/// What a scenario exercises, recognised from its contents (not its name), so the figures
/// and the summary text also fit user-written scenarios.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ScenarioKind {
    /// A double-lane-change road and no constraints: the accuracy/comfort trade-off.
    LaneChange,
    /// A stop line (as a constraint or a stop-sign speed profile).
    StopSign,
    /// A lead vehicle with a minimum gap.
    Following,
    /// At least one keep-out circle.
    Obstacle,
    /// Anything else.
    Other,
}

impl ScenarioKind {
    /// The kind of `world` (the first that applies: obstacle, following, stop sign, lane change).
    pub fn of(world: &World) -> Self {
        if !world.obstacles().is_empty() {
            ScenarioKind::Obstacle
        } else if world.lead_s(0.0).is_some() {
            ScenarioKind::Following
        } else if world.stop_line_s().is_some() {
            ScenarioKind::StopSign
        } else if matches!(world.scenario.road, RoadSpec::DoubleLaneChange { .. }) {
            ScenarioKind::LaneChange
        } else {
            ScenarioKind::Other
        }
    }

    /// One sentence on what a run of this kind shows and which metrics to read.
    pub fn what_it_shows(self) -> &'static str {
        match self {
            ScenarioKind::LaneChange => {
                "the accuracy/comfort trade-off of the comfort weight `a` (paper Figs. 9–10): \
                 lateral error should grow with `a` while jerk and steering rate fall, always \
                 inside the corridor (violation ≤ 1 cm)"
            }
            ScenarioKind::StopSign => {
                "a smooth stop despite the kink in the desired speed (paper Figs. 11–12): \
                 overshoot should be 0, the final speed near 0, acceleration and jerk moderate"
            }
            ScenarioKind::Following => {
                "the moving minimum-gap constraint (paper Figs. 13–14): the gap should never \
                 fall below the minimum, the speed should settle to the lead's, and the car \
                 should stay on the centre line (a large lateral error means weaving)"
            }
            ScenarioKind::Obstacle => {
                "the nonconvex keep-out constraint (paper Fig. 6, not simulated there): the \
                 clearance should stay ≥ the keep-out radius and the car should pass the \
                 obstacle (final speed near the desired one) rather than stop in front of it"
            }
            ScenarioKind::Other => "a user-defined scenario",
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use corridor_sim::Scenario;

    #[test]
    fn scenario_kinds_are_recognised() {
        let kinds: Vec<_> = Scenario::paper()
            .iter()
            .map(|s| (s.name.clone(), ScenarioKind::of(&s.world().unwrap())))
            .collect();
        for (name, kind) in [
            ("double-lane-change", ScenarioKind::LaneChange),
            ("stop-sign", ScenarioKind::StopSign),
            ("following", ScenarioKind::Following),
            ("obstacle", ScenarioKind::Obstacle),
        ] {
            assert!(
                kinds.contains(&(name.to_string(), kind)),
                "{name}: {kinds:?}"
            );
        }
    }
}
