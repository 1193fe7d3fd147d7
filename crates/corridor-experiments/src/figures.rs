//! The figures of `corridor reproduce`: the paper's Figs. 9–14 and the obstacle path, each
//! written as PNG and SVG with [`corridor_sim::plot::write_chart`].
//!
//! | file stem | shows |
//! |---|---|
//! | `fig09_dlc_paths` | double lane change: road boundaries, centre line and the path for every `a`, `paper` formulation |
//! | `fig09b_dlc_paths_default` | the same, `default` formulation |
//! | `fig10_dlc_lateral_error` | lateral error vs time for every `a`, `paper` |
//! | `fig10b_dlc_lateral_error_default` | the same, `default` |
//! | `fig11_stop_sign_position` | distance along the road vs time, both formulations, with the stop line |
//! | `fig12_stop_sign_speed` | speed vs time with each run's desired speed, both formulations |
//! | `fig13_following_positions` | ego and lead positions along the road vs time, both formulations |
//! | `fig14_following_speed` | speed vs time with the lead's and the desired speed, both formulations |
//! | `fig14b_following_gap` | gap to the lead vs time with the minimum gap, both formulations |
//! | `fig_obstacle_path` | paths of both formulations, road boundaries, the keep-out circle |
//!
//! Runs are picked by what their scenario contains ([`ScenarioKind`]), not by name. A figure
//! whose runs are not in the set is skipped.

use crate::scenario_kind::ScenarioKind;
use corridor_sim::output::RunRecord;
use corridor_sim::plot::{write_chart, Chart, PlotError, Series};
use corridor_sim::road::RoadPoint;
use corridor_sim::scenario::{SpeedSpec, World};
use std::path::Path;

/// One finished run and the world it ran in.
#[derive(Clone, Copy, Debug)]
pub struct FigureRun<'a> {
    /// The scenario's world (road, stop line, lead vehicle, obstacles).
    pub world: &'a World,
    /// What the run recorded.
    pub record: &'a RunRecord,
}

/// Every figure stem with its one-line description, in the order they are written.
pub const FIGURES: [(&str, &str); 10] = [
    (
        "fig09_dlc_paths",
        "double lane change, paths for each comfort weight `a` (paper formulation) with the road boundaries and centre line (paper Fig. 9)",
    ),
    (
        "fig09b_dlc_paths_default",
        "the same with the default formulation",
    ),
    (
        "fig10_dlc_lateral_error",
        "double lane change, lateral error vs time for each `a` (paper formulation; paper Fig. 10)",
    ),
    (
        "fig10b_dlc_lateral_error_default",
        "the same with the default formulation",
    ),
    (
        "fig11_stop_sign_position",
        "stop sign, distance along the road vs time with the stop line, both formulations (paper Fig. 11)",
    ),
    (
        "fig12_stop_sign_speed",
        "stop sign, speed vs time with the desired speed, both formulations (paper Fig. 12)",
    ),
    (
        "fig13_following_positions",
        "following, ego and lead positions along the road vs time, both formulations (paper Fig. 13)",
    ),
    (
        "fig14_following_speed",
        "following, speed vs time with the lead's and the desired speed, both formulations (paper Fig. 14)",
    ),
    (
        "fig14b_following_gap",
        "following, gap to the lead vs time with the minimum gap, both formulations (paper Fig. 14)",
    ),
    (
        "fig_obstacle_path",
        "obstacle, paths of both formulations with the road boundaries and the keep-out circle",
    ),
];

/// The description of figure `stem` (empty for an unknown stem).
pub fn describe(stem: &str) -> &'static str {
    FIGURES
        .iter()
        .find(|(name, _)| *name == stem)
        .map_or("", |(_, d)| d)
}

const GREY: usize = 7;
const RED: usize = 3;
const CENTRE: usize = 5;
/// Room above the data of time charts for the legend, as a fraction of the data's span.
const HEADROOM: f64 = 0.4;

fn formulation_color(formulation: &str) -> usize {
    match formulation {
        "paper" => 0,
        "default" => 1,
        _ => 2,
    }
}

/// `(t, state)` of every recorded period plus the final state.
fn samples(record: &RunRecord) -> Vec<(f64, corridor_api::State)> {
    let mut v: Vec<_> = record.steps.iter().map(|r| (r.t, r.state)).collect();
    if let Some(last) = record.steps.last() {
        v.push((last.t + record.dt, record.final_state));
    }
    v
}

fn path(record: &RunRecord) -> Vec<(f64, f64)> {
    samples(record)
        .into_iter()
        .map(|(_, z)| (z.x, z.y))
        .collect()
}

fn along_road(run: &FigureRun<'_>) -> Vec<(f64, f64)> {
    samples(run.record)
        .into_iter()
        .map(|(t, z)| (t, run.world.road.project(z.x, z.y).s))
        .collect()
}

fn speed(record: &RunRecord) -> Vec<(f64, f64)> {
    samples(record).into_iter().map(|(t, z)| (t, z.v)).collect()
}

fn time_span(runs: &[&FigureRun<'_>]) -> (f64, f64) {
    runs.iter()
        .flat_map(|r| samples(r.record))
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), (t, _)| {
            (lo.min(t), hi.max(t))
        })
}

/// Makes room for the legend (drawn in the upper right corner) above the data of a time
/// chart: an invisible one-point series raising the top of the vertical range by `fraction`
/// of the data's span.
fn with_headroom(mut chart: Chart, fraction: f64) -> Chart {
    let (lo, hi, t0) = chart.series.iter().flat_map(|s| s.points.iter()).fold(
        (f64::INFINITY, f64::NEG_INFINITY, f64::INFINITY),
        |(lo, hi, t0), &(t, y)| (lo.min(y), hi.max(y), t0.min(t)),
    );
    if lo.is_finite() && hi.is_finite() && t0.is_finite() {
        let span = (hi - lo).max(0.1);
        chart
            .series
            .push(Series::new("", vec![(t0, hi + fraction * span)], GREY));
    }
    chart
}

fn horizontal(label: impl Into<String>, (t0, t1): (f64, f64), y: f64, color: usize) -> Series {
    Series::new(label, vec![(t0, y), (t1, y)], color).dashed()
}

/// Road boundaries (solid grey) and centre line (dashed grey) over the stretch of road the
/// paths cover, with `margin_m` either side.
pub(crate) fn road_series(world: &World, paths: &[Vec<(f64, f64)>], margin_m: f64) -> Vec<Series> {
    let (lo, hi) =
        paths
            .iter()
            .flatten()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &(x, y)| {
                let s = world.road.project(x, y).s;
                (lo.min(s), hi.max(s))
            });
    let keep = |p: &&RoadPoint| !lo.is_finite() || (p.s >= lo - margin_m && p.s <= hi + margin_m);
    let mut points: Vec<RoadPoint> = world.road.points().iter().filter(keep).copied().collect();
    // A path beyond either end of the road drives on its straight extension
    // (`Road::at`): draw that too.
    if let (Some(first), Some(last)) = (points.first().copied(), points.last().copied()) {
        if lo.is_finite() && lo - margin_m < first.s {
            points.insert(0, world.road.at(lo - margin_m));
        }
        if hi.is_finite() && hi + margin_m > last.s {
            points.push(world.road.at(hi + margin_m));
        }
    }
    let (mut left, mut right, mut centre) = (Vec::new(), Vec::new(), Vec::new());
    for p in &points {
        let (sn, cs) = p.heading.sin_cos();
        left.push((p.x - sn * p.left, p.y + cs * p.left));
        right.push((p.x + sn * p.right, p.y - cs * p.right));
        centre.push((p.x, p.y));
    }
    vec![
        Series::new("road boundary", left, GREY),
        Series::new("", right, GREY),
        Series::new("centre line", centre, CENTRE).dashed(),
    ]
}

fn of_kind<'r, 'a>(runs: &'r [FigureRun<'a>], kind: ScenarioKind) -> Vec<&'r FigureRun<'a>> {
    runs.iter()
        .filter(|r| ScenarioKind::of(r.world) == kind)
        .collect()
}

fn sweep<'r, 'a>(runs: &[&'r FigureRun<'a>], formulation: &str) -> Vec<&'r FigureRun<'a>> {
    let mut v: Vec<_> = runs
        .iter()
        .copied()
        .filter(|r| r.record.formulation == formulation)
        .collect();
    v.sort_by(|a, b| a.record.comfort_weight.total_cmp(&b.record.comfort_weight));
    v
}

fn sweep_figures(runs: &[FigureRun<'_>]) -> Vec<(String, Chart)> {
    let lane = of_kind(runs, ScenarioKind::LaneChange);
    let mut out = Vec::new();
    for (formulation, paths_name, error_name) in [
        ("paper", "fig09_dlc_paths", "fig10_dlc_lateral_error"),
        (
            "default",
            "fig09b_dlc_paths_default",
            "fig10b_dlc_lateral_error_default",
        ),
    ] {
        let set = sweep(&lane, formulation);
        let Some(first) = set.first() else { continue };
        let paths: Vec<_> = set.iter().map(|r| path(r.record)).collect();
        let mut series = road_series(first.world, &paths, 5.0);
        for (i, (r, p)) in set.iter().zip(paths).enumerate() {
            series.push(Series::new(
                format!("a = {}", r.record.comfort_weight),
                p,
                i,
            ));
        }
        out.push((
            paths_name.to_string(),
            Chart {
                title: format!("Double lane change: paths for each comfort weight a ({formulation} formulation)"),
                x_label: "x (m)".into(),
                y_label: "y (m)".into(),
                series,
                ..Chart::default()
            },
        ));
        let series = set
            .iter()
            .enumerate()
            .map(|(i, r)| {
                let points = r
                    .record
                    .steps
                    .iter()
                    .map(|s| (s.t, s.lateral_error_m))
                    .collect();
                Series::new(format!("a = {}", r.record.comfort_weight), points, i)
            })
            .collect();
        out.push((
            error_name.to_string(),
            with_headroom(
                Chart {
                    title: format!("Double lane change: lateral error ({formulation} formulation)"),
                    x_label: "t (s)".into(),
                    y_label: "lateral error, positive left (m)".into(),
                    series,
                    ..Chart::default()
                },
                HEADROOM,
            ),
        ));
    }
    out
}

fn run_label(r: &FigureRun<'_>) -> String {
    format!("{} (a = {})", r.record.formulation, r.record.comfort_weight)
}

fn stop_sign_figures(runs: &[FigureRun<'_>]) -> Vec<(String, Chart)> {
    let set = of_kind(runs, ScenarioKind::StopSign);
    let Some(first) = set.first() else {
        return Vec::new();
    };
    let span = time_span(&set);
    let mut position: Vec<Series> = set
        .iter()
        .map(|r| {
            Series::new(
                run_label(r),
                along_road(r),
                formulation_color(&r.record.formulation),
            )
        })
        .collect();
    if let Some(line) = first.world.stop_line_s() {
        position.push(horizontal(
            format!("stop line (s = {line} m)"),
            span,
            line,
            RED,
        ));
        if let SpeedSpec::StopSign {
            detect_distance_m, ..
        } = first.world.scenario.desired_speed
        {
            position.push(horizontal(
                format!("sign detected ({detect_distance_m} m before)"),
                span,
                line - detect_distance_m,
                GREY,
            ));
        }
    }
    let mut speeds = Vec::new();
    for r in &set {
        let color = formulation_color(&r.record.formulation);
        speeds.push(Series::new(run_label(r), speed(r.record), color));
        let desired = r
            .record
            .steps
            .iter()
            .map(|s| (s.t, s.desired_speed))
            .collect();
        speeds.push(
            Series::new(
                format!("desired speed, {}", r.record.formulation),
                desired,
                color,
            )
            .dashed(),
        );
    }
    vec![
        (
            "fig11_stop_sign_position".into(),
            with_headroom(
                Chart {
                    title: "Stop sign: distance along the road".into(),
                    x_label: "t (s)".into(),
                    y_label: "s along the road (m)".into(),
                    series: position,
                    ..Chart::default()
                },
                HEADROOM,
            ),
        ),
        (
            "fig12_stop_sign_speed".into(),
            with_headroom(
                Chart {
                    title: "Stop sign: speed and desired speed".into(),
                    x_label: "t (s)".into(),
                    y_label: "v (m/s)".into(),
                    series: speeds,
                    ..Chart::default()
                },
                HEADROOM,
            ),
        ),
    ]
}

fn following_figures(runs: &[FigureRun<'_>]) -> Vec<(String, Chart)> {
    let set = of_kind(runs, ScenarioKind::Following);
    let Some(first) = set.first() else {
        return Vec::new();
    };
    let world = first.world;
    let (t0, t1) = time_span(&set);
    let times: Vec<f64> = samples(first.record).into_iter().map(|(t, _)| t).collect();
    let lead: Vec<(f64, f64, f64)> = times
        .iter()
        .filter_map(|&t| world.lead_s(t).map(|(s, gap)| (t, s, gap)))
        .collect();
    let min_gap = lead.first().map_or(0.0, |l| l.2);

    let mut positions: Vec<Series> = set
        .iter()
        .map(|r| {
            Series::new(
                format!("ego, {}", run_label(r)),
                along_road(r),
                formulation_color(&r.record.formulation),
            )
        })
        .collect();
    positions.push(
        Series::new(
            "lead vehicle",
            lead.iter().map(|l| (l.0, l.1)).collect(),
            GREY,
        )
        .dashed(),
    );
    positions.push(
        Series::new(
            format!("lead − min gap ({min_gap} m): the limit"),
            lead.iter().map(|l| (l.0, l.1 - l.2)).collect(),
            RED,
        )
        .dashed(),
    );

    let mut speeds: Vec<Series> = set
        .iter()
        .map(|r| {
            Series::new(
                run_label(r),
                speed(r.record),
                formulation_color(&r.record.formulation),
            )
        })
        .collect();
    let lead_speed = match (world.lead_s(0.0), world.lead_s(1.0)) {
        (Some(a), Some(b)) => b.0 - a.0,
        _ => 0.0,
    };
    speeds.push(horizontal(
        format!("lead speed ({lead_speed} m/s)"),
        (t0, t1),
        lead_speed,
        GREY,
    ));
    let desired = first
        .record
        .steps
        .iter()
        .map(|s| (s.t, s.desired_speed))
        .collect();
    speeds.push(Series::new("desired speed", desired, RED).dashed());

    let mut gaps: Vec<Series> = set
        .iter()
        .map(|r| {
            let points = along_road(r)
                .into_iter()
                .filter_map(|(t, s)| r.world.lead_s(t).map(|(lead, _)| (t, lead - s)))
                .collect();
            Series::new(
                run_label(r),
                points,
                formulation_color(&r.record.formulation),
            )
        })
        .collect();
    gaps.push(horizontal(
        format!("minimum gap ({min_gap} m)"),
        (t0, t1),
        min_gap,
        RED,
    ));
    vec![
        (
            "fig13_following_positions".into(),
            with_headroom(
                Chart {
                    title: "Following: positions along the road".into(),
                    x_label: "t (s)".into(),
                    y_label: "s along the road (m)".into(),
                    series: positions,
                    ..Chart::default()
                },
                HEADROOM,
            ),
        ),
        (
            "fig14_following_speed".into(),
            with_headroom(
                Chart {
                    title: "Following: speed".into(),
                    x_label: "t (s)".into(),
                    y_label: "v (m/s)".into(),
                    series: speeds,
                    ..Chart::default()
                },
                HEADROOM,
            ),
        ),
        (
            "fig14b_following_gap".into(),
            with_headroom(
                Chart {
                    title: "Following: gap to the lead vehicle".into(),
                    x_label: "t (s)".into(),
                    y_label: "gap along the road (m)".into(),
                    series: gaps,
                    ..Chart::default()
                },
                HEADROOM,
            ),
        ),
    ]
}

fn obstacle_figures(runs: &[FigureRun<'_>]) -> Vec<(String, Chart)> {
    let set = of_kind(runs, ScenarioKind::Obstacle);
    let Some(first) = set.first() else {
        return Vec::new();
    };
    let paths: Vec<_> = set.iter().map(|r| path(r.record)).collect();
    let mut series = road_series(first.world, &paths, 5.0);
    for (r, p) in set.iter().zip(paths) {
        series.push(Series::new(
            run_label(r),
            p,
            formulation_color(&r.record.formulation),
        ));
    }
    // The obstacle's own circle (what the default runs keep the body clear of) and the one
    // grown for the reference point (what the paper's runs keep the point out of).
    let world = &first.world;
    let circles = world
        .obstacles()
        .iter()
        .chain(&world.obstacles_sized(corridor_sim::ObstacleSizes::PointMass))
        .map(|c| (c.x, c.y, c.radius))
        .collect();
    vec![(
        "fig_obstacle_path".into(),
        Chart {
            title: "Obstacle: paths around the keep-out circle (black; axes not to scale)".into(),
            x_label: "x (m)".into(),
            y_label: "y (m)".into(),
            series,
            circles,
            ..Chart::default()
        },
    )]
}

/// The charts for `runs`, each with its file stem, in the order of [`FIGURES`]; figures
/// whose runs are missing are left out.
pub fn charts(runs: &[FigureRun<'_>]) -> Vec<(String, Chart)> {
    let mut all = sweep_figures(runs);
    all.extend(stop_sign_figures(runs));
    all.extend(following_figures(runs));
    all.extend(obstacle_figures(runs));
    all.sort_by_key(|(stem, _)| FIGURES.iter().position(|(name, _)| name == stem));
    all
}

/// Writes every chart of [`charts`] as `<dir>/<stem>.png` and `<dir>/<stem>.svg`; returns
/// the stems written.
///
/// # Errors
/// [`PlotError`] when the font is missing or a file cannot be drawn.
pub fn write_figures(runs: &[FigureRun<'_>], dir: &Path) -> Result<Vec<String>, PlotError> {
    let mut written = Vec::new();
    for (stem, chart) in charts(runs) {
        write_chart(&chart, &dir.join(&stem))?;
        written.push(stem);
    }
    Ok(written)
}

#[cfg(test)]
mod tests {
    use super::*;
    use corridor_api::{Control, State};
    use corridor_sim::metrics::{Metrics, StepRecord};
    use corridor_sim::Scenario;

    /// A fake run that drives along the centre line at the scenario's start speed.
    fn record(world: &World, formulation: &str, a: f64) -> RunRecord {
        let dt = 0.5;
        let z0 = world.initial_state();
        let steps: Vec<StepRecord> = (0..6)
            .map(|i| {
                let t = i as f64 * dt;
                let p = world.road.at(world.scenario.initial_state.s_m + z0.v * t);
                StepRecord {
                    t,
                    state: State::new(p.x, p.y, p.heading, z0.v),
                    control: Control::default(),
                    desired_speed: z0.v,
                    lateral_error_m: 0.0,
                    solve_time_ms: 1.0,
                    iterations: 3,
                    status: "solved".into(),
                    fallback: false,
                    deadline_missed: false,
                }
            })
            .collect();
        RunRecord {
            scenario: world.scenario.name.clone(),
            formulation: formulation.into(),
            comfort_weight: a,
            backend: "test".into(),
            dt,
            deadline_ms: None,
            footprint: "reference-point".into(),
            lookahead_s: 2.25,
            final_state: steps[5].state,
            steps,
            metrics: Metrics::default(),
        }
    }

    #[test]
    fn every_figure_has_the_series_it_promises() {
        let worlds: Vec<World> = Scenario::paper()
            .iter()
            .map(|s| s.world().unwrap())
            .collect();
        let mut records = Vec::new();
        let mut owners = Vec::new();
        for (i, w) in worlds.iter().enumerate() {
            let weights: &[f64] = if ScenarioKind::of(w) == ScenarioKind::LaneChange {
                &[0.01, 1.0, 100.0]
            } else {
                &[1.0]
            };
            for f in ["paper", "default"] {
                for &a in weights {
                    records.push(record(w, f, a));
                    owners.push(i);
                }
            }
        }
        let runs: Vec<FigureRun<'_>> = owners
            .iter()
            .zip(&records)
            .map(|(&i, record)| FigureRun {
                world: &worlds[i],
                record,
            })
            .collect();
        let charts = charts(&runs);
        let stems: Vec<&str> = charts.iter().map(|c| c.0.as_str()).collect();
        let expected: Vec<&str> = FIGURES.iter().map(|f| f.0).collect();
        assert_eq!(stems, expected);
        let get = |stem: &str| &charts.iter().find(|c| c.0 == stem).unwrap().1;
        let labels = |stem: &str| -> Vec<String> {
            get(stem).series.iter().map(|s| s.label.clone()).collect()
        };
        // Fig. 9: 3 road lines + one path per a, sorted by a.
        assert_eq!(
            labels("fig09_dlc_paths"),
            [
                "road boundary",
                "",
                "centre line",
                "a = 0.01",
                "a = 1",
                "a = 100"
            ]
        );
        let drawn = |stem: &str| {
            get(stem)
                .series
                .iter()
                .filter(|s| s.points.len() > 1)
                .count()
        };
        assert_eq!(drawn("fig10b_dlc_lateral_error_default"), 3);
        assert!(labels("fig11_stop_sign_position").contains(&"stop line (s = 30 m)".to_string()));
        assert_eq!(drawn("fig12_stop_sign_speed"), 4);
        // Time charts leave room for the legend above the data.
        let top = |c: &Chart, all: bool| {
            c.series
                .iter()
                .filter(|s| all || s.points.len() > 1)
                .flat_map(|s| s.points.iter().map(|p| p.1))
                .fold(f64::NEG_INFINITY, f64::max)
        };
        let speed_chart = get("fig12_stop_sign_speed");
        assert!(top(speed_chart, true) > top(speed_chart, false));
        assert!(labels("fig14b_following_gap").contains(&"minimum gap (8 m)".to_string()));
        let speed = get("fig14_following_speed");
        assert!(speed
            .series
            .iter()
            .any(|s| s.label == "lead speed (3.75 m/s)"));
        // The gap of a car at 4 m/s starting 12 m behind a car at 3.75 m/s.
        let gap = &get("fig14b_following_gap").series[0].points;
        assert!((gap[0].1 - 12.0).abs() < 1e-6 && (gap[2].1 - 11.75).abs() < 1e-6);
        let obstacle = get("fig_obstacle_path");
        assert_eq!(obstacle.circles.len(), 2);
        assert!((obstacle.circles[0].2 - 1.0).abs() < 1e-12);
        assert!((obstacle.circles[1].2 - 2.0).abs() < 1e-12);
        for (stem, _) in FIGURES {
            assert!(!describe(stem).is_empty());
        }
    }

    #[test]
    fn missing_runs_leave_their_figures_out() {
        let world = Scenario::paper_named("stop-sign").unwrap().world().unwrap();
        let rec = record(&world, "paper", 1.0);
        let runs = [FigureRun {
            world: &world,
            record: &rec,
        }];
        let stems: Vec<String> = charts(&runs).into_iter().map(|c| c.0).collect();
        assert_eq!(stems, ["fig11_stop_sign_position", "fig12_stop_sign_speed"]);
    }
}
