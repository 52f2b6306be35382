//! `stcs replay`: pictures of the paths a repeat has learned, like the
//! paper's Fig. 7.
//!
//! For each requested stage (a `repeat-<k>/snapshot-<T>.json` written when
//! trial T completed, or the repeat's `checkpoint.json`), a fresh engine is
//! built from the stored state with its generator reseeded by `--seed`, and
//! runs one exploit trial with the path recorded. The stored files are only
//! read. Every stage becomes one panel, side by side, in one SVG and one PNG:
//! the robot's arena, box, light, start and goal regions (or the grid
//! world's unit square and goal), the path, each match-set formation as a
//! numbered dot and each bump as a cross.

use crate::args::ReplayArgs;
use crate::config::{load_run_config, Config, EnvConfig};
use crate::engine::RunEngine;
use crate::runner::{load_state, repeat_dir, snapshot_path, stored_trial};
use crate::with_engine;
use anyhow::{anyhow, bail, Context, Result};
use plotters::coord::Shift;
use plotters::prelude::*;
use stcs::tcs::{PathPoint, TrialReport};
use std::path::{Path, PathBuf};

/// Panel size in pixels.
const PANEL: (u32, u32) = (560, 600);
/// Most path points drawn as the line (longer paths are thinned; marks are not).
const MAX_LINE_POINTS: usize = 4000;
/// Most \[M\] numbers written per panel (every dot is drawn).
const MAX_LABELS: usize = 25;

/// Where a stage comes from.
#[derive(Clone, Debug)]
struct Stage {
    trial: u64,
    path: PathBuf,
    checkpoint: bool,
}

/// One replayed stage.
struct Panel {
    stage: Stage,
    report: TrialReport,
}

/// What is drawn under the path.
enum Scene {
    Robot {
        arena: (f64, f64, f64, f64),
        obstacle: (f64, f64, f64, f64),
        light: (f64, f64),
        start_line: f64,
        goal_line: f64,
    },
    Grid {
        goal: f64,
    },
}

impl Scene {
    fn of(env: &EnvConfig) -> Result<Self> {
        match env {
            EnvConfig::Robot(c) => {
                let r = stcs_envs::robot::Robot::new(c.clone()).map_err(|e| anyhow!("{e}"))?;
                let (a, o) = (r.arena(), r.obstacle());
                let l = r.light_position();
                Ok(Scene::Robot {
                    arena: (a.x_min, a.y_min, a.x_max, a.y_max),
                    obstacle: (o.x_min, o.y_min, o.x_max, o.y_max),
                    light: (l[0], l[1]),
                    start_line: r.start_line(),
                    goal_line: r.goal_line(),
                })
            }
            EnvConfig::Grid(g) => Ok(Scene::Grid { goal: g.goal }),
            other => bail!(
                "replay draws the robot and the grid world only, not `{}`",
                other.kind()
            ),
        }
    }

    fn bounds(&self) -> (f64, f64, f64, f64) {
        match self {
            Scene::Robot { arena, .. } => *arena,
            Scene::Grid { .. } => (0.0, 0.0, 1.0, 1.0),
        }
    }
}

/// What [`replay`] wrote.
#[derive(Clone, Debug)]
pub struct Replayed {
    /// The SVG file.
    pub svg: PathBuf,
    /// The PNG file.
    pub png: PathBuf,
    /// One line per panel (stage): its trial and the path's macro and agent
    /// steps, as the pictures title them.
    pub titles: Vec<String>,
}

/// Draw the replay of `a.dir`; returns the files written and the panels'
/// titles.
pub fn replay(a: &ReplayArgs) -> Result<Replayed> {
    let (config, _) = load_run_config(&a.dir)?;
    if a.repeat >= config.repeats {
        bail!(
            "--repeat {} is out of range: the run has {} repeats (0..{})",
            a.repeat,
            config.repeats,
            config.repeats
        );
    }
    let scene = Scene::of(&config.environment)?;
    let available = stages(&a.dir, a.repeat)?;
    if available.is_empty() {
        bail!(
            "repeat {} of {} has no snapshot or checkpoint yet (snapshots are saved after the trials in the config's `snapshots` = {:?})",
            a.repeat,
            a.dir.display(),
            config.snapshots
        );
    }
    let chosen: Vec<Stage> = if a.trials.is_empty() {
        available.clone()
    } else {
        a.trials
            .iter()
            .map(|&t| {
                available
                    .iter()
                    .find(|s| s.trial == t)
                    .cloned()
                    .ok_or_else(|| {
                        anyhow!(
                            "repeat {} has no snapshot for trial {t} (available: {})",
                            a.repeat,
                            list(&available)
                        )
                    })
            })
            .collect::<Result<_>>()?
    };
    let (svg, png) = out_paths(a)?;
    let mut panels = Vec::new();
    for stage in chosen {
        let report = with_engine!(config, replay_stage(&config, &stage.path, a.seed))
            .with_context(|| format!("replaying {}", stage.path.display()))?;
        if report.path.as_ref().is_none_or(|p| p.is_empty()) {
            bail!("internal: the engine recorded no path");
        }
        panels.push(Panel { stage, report });
    }
    write_pictures(&svg, &png, &scene, &panels)?;
    let titles = panels.iter().map(title).collect();
    Ok(Replayed { svg, png, titles })
}

fn replay_stage<E: RunEngine>(config: &Config, path: &Path, seed: u64) -> Result<TrialReport> {
    let (_, state) = load_state::<E::State>(path)?;
    E::replay(config, state, seed)
}

/// Every stage on disk, by trial: the snapshots, and the checkpoint unless a
/// snapshot has its trial.
fn stages(dir: &Path, k: u64) -> Result<Vec<Stage>> {
    let rdir = repeat_dir(dir, k);
    let mut out = Vec::new();
    if rdir.is_dir() {
        let entries =
            std::fs::read_dir(&rdir).with_context(|| format!("cannot read {}", rdir.display()))?;
        for e in entries {
            let e = e.with_context(|| format!("cannot read {}", rdir.display()))?;
            let name = e.file_name().to_string_lossy().into_owned();
            let t = name
                .strip_prefix("snapshot-")
                .and_then(|r| r.strip_suffix(".json"))
                .and_then(|t| t.parse::<u64>().ok());
            if let Some(t) = t {
                out.push(Stage {
                    trial: t,
                    path: snapshot_path(dir, k, t),
                    checkpoint: false,
                });
            }
        }
    }
    let ckpt = rdir.join("checkpoint.json");
    if ckpt.is_file() {
        let t = stored_trial(&ckpt)?;
        if !out.iter().any(|s| s.trial == t) {
            out.push(Stage {
                trial: t,
                path: ckpt,
                checkpoint: true,
            });
        }
    }
    out.sort_by_key(|s| s.trial);
    Ok(out)
}

fn list(stages: &[Stage]) -> String {
    stages
        .iter()
        .map(|s| {
            if s.checkpoint {
                format!("{} (checkpoint)", s.trial)
            } else {
                s.trial.to_string()
            }
        })
        .collect::<Vec<_>>()
        .join(", ")
}

/// `--out`: a `.svg` or `.png` file (both are written), or a directory.
fn out_paths(a: &ReplayArgs) -> Result<(PathBuf, PathBuf)> {
    let name = format!("repeat-{}", a.repeat);
    let base = match &a.out {
        None => a.dir.join("replay").join(name),
        Some(p) => {
            let ext = p
                .extension()
                .map(|e| e.to_string_lossy().to_ascii_lowercase());
            match ext.as_deref() {
                Some("svg") | Some("png") => p.with_extension(""),
                _ if p.is_file() => bail!(
                    "--out {} is an existing file that is not .svg or .png",
                    p.display()
                ),
                Some(e) => bail!(
                    "--out {}: `.{e}` is neither .svg nor .png (or give a directory)",
                    p.display()
                ),
                None => p.join(name),
            }
        }
    };
    if let Some(parent) = base.parent().filter(|p| !p.as_os_str().is_empty()) {
        crate::output::create_dir(parent)?;
    }
    Ok((base.with_extension("svg"), base.with_extension("png")))
}

fn title(p: &Panel) -> String {
    let r = &p.report;
    format!(
        "trial {}{}: {} macro steps, {} agent steps, reached goal {}",
        p.stage.trial,
        if p.stage.checkpoint { " (ckpt)" } else { "" },
        r.macro_steps,
        r.agent_steps,
        if r.reached_goal { "yes" } else { "no" }
    )
}

fn write_pictures(svg: &Path, png: &Path, scene: &Scene, panels: &[Panel]) -> Result<()> {
    let tmp = |p: &Path, ext: &str| {
        let name = p.file_name().map(|n| n.to_string_lossy().into_owned());
        p.with_file_name(format!(
            ".{}.tmp-{}.{ext}",
            name.unwrap_or_default(),
            std::process::id()
        ))
    };
    let (tmp_svg, tmp_png) = (tmp(svg, "svg"), tmp(png, "png"));
    let size = (PANEL.0 * panels.len() as u32, PANEL.1);
    let result = (|| {
        draw(
            SVGBackend::new(&tmp_svg, size).into_drawing_area(),
            scene,
            panels,
        )?;
        draw(
            BitMapBackend::new(&tmp_png, size).into_drawing_area(),
            scene,
            panels,
        )?;
        for (t, dst) in [(&tmp_svg, svg), (&tmp_png, png)] {
            std::fs::rename(t, dst).map_err(|e| anyhow!("cannot write {}: {e}", dst.display()))?;
        }
        Ok(())
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp_svg);
        let _ = std::fs::remove_file(&tmp_png);
    }
    result
}

fn draw<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    scene: &Scene,
    panels: &[Panel],
) -> Result<()>
where
    DB::ErrorType: 'static,
{
    let err = |e: DrawingAreaErrorKind<DB::ErrorType>| anyhow!("cannot draw the replay: {e}");
    root.fill(&WHITE).map_err(err)?;
    let areas = root.split_evenly((1, panels.len()));
    for (area, p) in areas.iter().zip(panels) {
        draw_panel(area, scene, p).map_err(err)?;
    }
    root.present().map_err(err)?;
    Ok(())
}

/// The path split into polylines without zero-length segments or turns
/// sharper than 120 degrees (a bump's reversal, a grid world's about-turn):
/// thick polylines are drawn with mitred joins, which spike at such corners.
fn polylines(points: &[(f64, f64)]) -> Vec<Vec<(f64, f64)>> {
    let mut out: Vec<Vec<(f64, f64)>> = Vec::new();
    let mut cur: Vec<(f64, f64)> = Vec::new();
    for &p in points {
        let n = cur.len();
        if n > 0 {
            let q = cur[n - 1];
            if (p.0 - q.0).hypot(p.1 - q.1) < 1e-9 {
                continue;
            }
            if n > 1 {
                let o = cur[n - 2];
                let (ax, ay) = (q.0 - o.0, q.1 - o.1);
                let (bx, by) = (p.0 - q.0, p.1 - q.1);
                let cos = (ax * bx + ay * by) / (ax.hypot(ay) * bx.hypot(by));
                if cos < -0.5 {
                    out.push(std::mem::replace(&mut cur, vec![q]));
                }
            }
        }
        cur.push(p);
    }
    if !cur.is_empty() {
        out.push(cur);
    }
    out
}

/// The number written next to each \[M\] dot: formations within `near` of an
/// earlier one share its label (`3`, `3-20` for a run, `3,5` or `3,5..`
/// otherwise) and get none of their own, so piled-up dots stay
/// readable; with more than [`MAX_LABELS`] groups only every few are numbered.
fn formation_labels(points: &[(f64, f64)], near: f64) -> Vec<String> {
    let mut groups: Vec<(usize, Vec<usize>)> = Vec::new();
    for (i, &(x, y)) in points.iter().enumerate() {
        let hit = groups.iter_mut().find(|(first, _)| {
            let (gx, gy) = points[*first];
            (gx - x).hypot(gy - y) <= near
        });
        match hit {
            Some((_, members)) => members.push(i),
            None => groups.push((i, vec![i])),
        }
    }
    let every = groups.len().div_ceil(MAX_LABELS).max(1);
    let mut out = vec![String::new(); points.len()];
    let last = groups.len().saturating_sub(1);
    for (g, (first, members)) in groups.iter().enumerate() {
        if g % every != 0 && g != last {
            continue;
        }
        let n: Vec<usize> = members.iter().map(|i| i + 1).collect();
        let contiguous = n.windows(2).all(|w| w[1] == w[0] + 1);
        out[*first] = match n.as_slice() {
            [one] => one.to_string(),
            [a, .., b] if contiguous => format!("{a}-{b}"),
            [a, b] => format!("{a},{b}"),
            [a, b, ..] => format!("{a},{b}.."),
            [] => String::new(),
        };
    }
    out
}

const PATH_COLOR: RGBColor = RGBColor(0x1f, 0x77, 0xb4);
const MARK_COLOR: RGBColor = RGBColor(0xd6, 0x27, 0x28);

fn draw_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    scene: &Scene,
    p: &Panel,
) -> std::result::Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let (x0, y0, x1, y1) = scene.bounds();
    let pad = 0.02 * (x1 - x0);
    let mut chart = ChartBuilder::on(area)
        .caption(title(p), ("sans-serif", 15))
        .margin(10)
        .x_label_area_size(28)
        .y_label_area_size(36)
        .build_cartesian_2d((x0 - pad)..(x1 + pad), (y0 - pad)..(y1 + pad))?;
    chart
        .configure_mesh()
        .light_line_style(WHITE)
        .bold_line_style(RGBColor(0xee, 0xee, 0xee))
        .label_style(("sans-serif", 12))
        .x_label_formatter(&|v| format!("{:.1}", v + 0.0))
        .y_label_formatter(&|v| format!("{:.1}", v + 0.0))
        .draw()?;
    let start_fill = RGBColor(0x9e, 0xc9, 0xe8).mix(0.45);
    let goal_fill = RGBColor(0x98, 0xdf, 0x8a).mix(0.6);
    let frame = [(x0, y0), (x1, y1)];
    match scene {
        Scene::Robot {
            obstacle,
            light,
            start_line,
            goal_line,
            ..
        } => {
            let (s, g) = (*start_line, *goal_line);
            // Start region x + y < s and goal region x + y > g, clipped to the arena.
            chart.draw_series(std::iter::once(Polygon::new(
                vec![(x0, y0), (x0, s - x0), (s - y0, y0)],
                start_fill.filled(),
            )))?;
            chart.draw_series(std::iter::once(PathElement::new(
                vec![(x0, s - x0), (s - y0, y0)],
                RGBColor(0x1f, 0x4e, 0x9e).stroke_width(2),
            )))?;
            chart.draw_series(std::iter::once(Polygon::new(
                vec![(g - y1, y1), (x1, y1), (x1, g - x1)],
                goal_fill.filled(),
            )))?;
            chart.draw_series(std::iter::once(PathElement::new(
                vec![(g - y1, y1), (x1, g - x1)],
                RGBColor(0x2c, 0xa0, 0x2c).stroke_width(2),
            )))?;
            chart.draw_series(std::iter::once(Rectangle::new(
                [(obstacle.0, obstacle.1), (obstacle.2, obstacle.3)],
                RGBColor(0x99, 0x99, 0x99).filled(),
            )))?;
            chart.draw_series(std::iter::once(
                EmptyElement::at(*light)
                    + Circle::new((0, 0), 9, RGBColor(0xff, 0xd7, 0x00).filled())
                    + Circle::new((0, 0), 9, RGBColor(0xff, 0x8c, 0x00).stroke_width(2))
                    + Text::new("light", (-44, 6), ("sans-serif", 13)),
            ))?;
        }
        Scene::Grid { goal } => {
            let g = *goal;
            chart.draw_series(std::iter::once(Polygon::new(
                vec![(g - y1, y1), (x1, y1), (x1, g - x1)],
                goal_fill.filled(),
            )))?;
        }
    }
    chart.draw_series(std::iter::once(Rectangle::new(
        frame,
        BLACK.stroke_width(2),
    )))?;

    let path = p.report.path.as_deref().unwrap_or(&[]);
    let xy = |pt: &PathPoint| (pt.state[0], pt.state[1]);
    let every = path.len().div_ceil(MAX_LINE_POINTS).max(1);
    let thinned: Vec<(f64, f64)> = path
        .iter()
        .enumerate()
        .filter(|(i, pt)| i % every == 0 || *i + 1 == path.len() || pt.forced_drop)
        .map(|(_, pt)| xy(pt))
        .collect();
    let mut pieces = polylines(&thinned).into_iter();
    if let Some(first) = pieces.next() {
        chart
            .draw_series(std::iter::once(PathElement::new(
                first,
                PATH_COLOR.stroke_width(2),
            )))?
            .label("path")
            .legend(|(x, y)| {
                PathElement::new(vec![(x, y), (x + 16, y)], PATH_COLOR.stroke_width(2))
            });
    }
    chart.draw_series(pieces.map(|p| PathElement::new(p, PATH_COLOR.stroke_width(2))))?;
    if let (Scene::Robot { .. }, Some(first)) = (scene, path.first()) {
        if let Some(&h) = first.state.get(2) {
            let (sx, sy) = xy(first);
            let len = 0.08 * (x1 - x0) / 2.0;
            chart.draw_series(std::iter::once(PathElement::new(
                vec![(sx, sy), (sx + len * h.cos(), sy + len * h.sin())],
                BLACK.stroke_width(2),
            )))?;
        }
    }
    // An [M] is formed at the state before the step that starts its action
    // set; a bump happens on the step that reports the forced drop, so its
    // cross goes where the robot was before it (the path then jumps back).
    let formations: Vec<(f64, f64)> = path
        .iter()
        .enumerate()
        .filter(|(_, pt)| pt.new_match_set)
        .map(|(i, _)| xy(&path[i.saturating_sub(1)]))
        .collect();
    let bumps: Vec<(f64, f64)> = path
        .iter()
        .enumerate()
        .filter(|(_, pt)| pt.forced_drop)
        .map(|(i, _)| xy(&path[i.saturating_sub(1)]))
        .collect();
    if let Scene::Robot { .. } = scene {
        chart
            .draw_series(
                bumps
                    .iter()
                    .map(|&c| Cross::new(c, 6, BLACK.stroke_width(2))),
            )?
            .label("bump")
            .legend(|(x, y)| Cross::new((x + 8, y), 5, BLACK.stroke_width(2)));
    }
    let labels = formation_labels(&formations, 0.02 * (x1 - x0));
    chart
        .draw_series(formations.iter().zip(labels).map(|(&c, text)| {
            EmptyElement::at(c)
                + Circle::new((0, 0), 4, MARK_COLOR.filled())
                + Text::new(
                    text,
                    (5, -14),
                    ("sans-serif", 12).into_font().color(&MARK_COLOR),
                )
        }))?
        .label("[M] formed (numbered)")
        .legend(|(x, y)| Circle::new((x + 8, y), 4, MARK_COLOR.filled()));
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperLeft)
        .background_style(WHITE.mix(0.85))
        .border_style(RGBColor(0xaa, 0xaa, 0xaa))
        .label_font(("sans-serif", 12))
        .draw()?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::formation_labels;

    #[test]
    fn piled_up_formations_share_one_label() {
        let p = [(0.0, 0.0), (0.5, 0.5), (0.5, 0.5), (0.5, 0.5), (0.0, 0.0)];
        assert_eq!(formation_labels(&p, 0.01), ["1,5", "2-4", "", "", ""]);
        let many: Vec<_> = (0..6).map(|i| ((i % 2) as f64, 0.0)).collect();
        assert_eq!(formation_labels(&many, 0.01)[0], "1,3..");
    }

    #[test]
    fn polylines_split_at_about_turns_and_skip_repeats() {
        let p = [
            (0.0, 0.0),
            (1.0, 0.0),
            (1.0, 0.0),
            (1.0, 1.0),
            (1.0, 0.5),
            (2.0, 0.5),
        ];
        assert_eq!(
            super::polylines(&p),
            vec![
                vec![(0.0, 0.0), (1.0, 0.0), (1.0, 1.0)],
                vec![(1.0, 1.0), (1.0, 0.5), (2.0, 0.5)]
            ]
        );
    }
}
