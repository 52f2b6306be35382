//! One repeat of an experiment: the trial schedule and its metrics.

use crate::env::{Environment, Optimum};
use crate::lcs::PopulationSummary;
use crate::net::Network;
use crate::tcs::{PhaseTimes, Tcs, TcsError, TrialMode};
use serde::{Deserialize, Serialize};

/// What one trial produced, as the experiment loop needs it.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct TrialStats {
    /// Match-set formations in the trial; a trial that ends without reaching
    /// the goal counts the macro-step limit (`max_macro_steps`), whatever
    /// ended it.
    pub macro_steps: u64,
    /// Environment steps in the trial.
    pub agent_steps: u64,
    /// Times the action changed inside an action set (without a new match set).
    pub action_switches: u64,
    /// Actions covering could not supply (see `TrialReport::covering_failures`).
    #[serde(default)]
    pub covering_failures: u64,
    /// Match sets left empty, where a random action was taken.
    #[serde(default)]
    pub empty_match_sets: u64,
}

/// What the experiment loop needs from a classifier system bound to an
/// environment. Implementations are deterministic given their seeded state.
pub trait Engine {
    /// Why a trial could not run.
    type Error;

    /// Run one whole trial in `mode`.
    fn run_trial(&mut self, mode: TrialMode) -> Result<TrialStats, Self::Error>;

    /// Whether the environment has a static start (stability trials).
    fn has_static_start(&self) -> bool;

    /// Population statistics now.
    fn summary(&self) -> PopulationSummary;

    /// Wall time per phase of the trial loop so far (zeros if the engine
    /// does not measure it).
    fn phase_times(&self) -> PhaseTimes {
        PhaseTimes::default()
    }
}

impl<N: Network, E: Environment> Engine for Tcs<N, E> {
    type Error = TcsError;

    fn run_trial(&mut self, mode: TrialMode) -> Result<TrialStats, TcsError> {
        let r = self.trial(mode, false)?;
        // Under the default timer a failed trial has formed the limit's
        // macro steps already; under `t_drop_timer = "action"` it may end on
        // the agent-step budget after fewer, and is charged the same.
        let macro_steps = if r.reached_goal {
            r.macro_steps
        } else {
            r.macro_steps.max(self.params().max_macro_steps)
        };
        Ok(TrialStats {
            macro_steps: macro_steps as u64,
            agent_steps: r.agent_steps as u64,
            action_switches: r.action_switches as u64,
            covering_failures: r.covering_failures as u64,
            empty_match_sets: r.empty_match_sets as u64,
        })
    }

    fn has_static_start(&self) -> bool {
        has_static_start(self.env())
    }

    fn phase_times(&self) -> PhaseTimes {
        Tcs::phase_times(self)
    }

    fn summary(&self) -> PopulationSummary {
        self.population().summary()
    }
}

/// Whether `env` has a static start, asked of a clone so that neither the
/// environment nor any engine generator is disturbed.
pub fn has_static_start<E: Environment>(env: &E) -> bool {
    let mut probe = env.clone();
    let mut obs = vec![0.0; env.state_dim()];
    probe.reset_static(&mut crate::rng::rng_from_seed(0), &mut obs)
}

/// The metrics CSV columns, in order (the fields of [`MetricsRow`]).
pub const METRICS_COLUMNS: [&str; 19] = [
    "trial",
    "exploit_macro_steps",
    "exploit_agent_steps",
    "static_macro_steps",
    "static_agent_steps",
    "macroclassifiers",
    "numerosity",
    "hidden_neurons",
    "connected_hidden_neurons",
    "connectivity",
    "mu",
    "tau",
    "psi",
    "omega",
    "mean_error",
    "action_switches",
    "covering_failures",
    "empty_match_sets",
    "elapsed_s",
];

/// One row of metrics, produced every `metrics_interval` trials. Step
/// counts are means over the interval's exploit (or static) trials; the
/// population columns are the [`PopulationSummary`] at the row's trial.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct MetricsRow {
    /// Trials done (explore and exploit).
    pub trial: u64,
    /// Mean macro steps of the window's exploit trials.
    pub exploit_macro_steps: f64,
    /// Mean agent steps of the window's exploit trials.
    pub exploit_agent_steps: f64,
    /// Mean macro steps of the window's static trials (`None` without a static start).
    pub static_macro_steps: Option<f64>,
    /// Mean agent steps of the window's static trials.
    pub static_agent_steps: Option<f64>,
    /// Distinct classifiers.
    pub macroclassifiers: usize,
    /// Summed numerosity.
    pub numerosity: u64,
    /// Mean hidden neurons (numerosity-weighted).
    pub hidden_neurons: f64,
    /// Mean connected hidden neurons.
    pub connected_hidden_neurons: f64,
    /// Mean connectivity (fraction).
    pub connectivity: f64,
    /// Mean `mu`.
    pub mu: f64,
    /// Mean `tau`.
    pub tau: f64,
    /// Mean `psi`.
    pub psi: f64,
    /// Mean `omega`.
    pub omega: f64,
    /// Mean prediction error.
    pub mean_error: f64,
    /// Mean in-\[A\] action switches per exploit trial.
    pub action_switches: f64,
    /// Actions covering could not supply, summed over the window's trials
    /// (`engine.covering_attempts` random networks each).
    #[serde(default)]
    pub covering_failures: u64,
    /// Match sets left empty (a random action taken), summed over the
    /// window's trials of every kind.
    #[serde(default)]
    pub empty_match_sets: u64,
    /// Wall seconds since the repeat started (the only non-deterministic field).
    pub elapsed_s: f64,
}

impl MetricsRow {
    /// The value of a metric by its column name, `None` for an unknown name
    /// or an empty static column.
    pub fn value(&self, column: &str) -> Option<f64> {
        Some(match column {
            "trial" => self.trial as f64,
            "exploit_macro_steps" => self.exploit_macro_steps,
            "exploit_agent_steps" => self.exploit_agent_steps,
            "static_macro_steps" => self.static_macro_steps?,
            "static_agent_steps" => self.static_agent_steps?,
            "macroclassifiers" => self.macroclassifiers as f64,
            "numerosity" => self.numerosity as f64,
            "hidden_neurons" => self.hidden_neurons,
            "connected_hidden_neurons" => self.connected_hidden_neurons,
            "connectivity" => self.connectivity,
            "mu" => self.mu,
            "tau" => self.tau,
            "psi" => self.psi,
            "omega" => self.omega,
            "mean_error" => self.mean_error,
            "action_switches" => self.action_switches,
            "covering_failures" => self.covering_failures as f64,
            "empty_match_sets" => self.empty_match_sets as f64,
            "elapsed_s" => self.elapsed_s,
            _ => return None,
        })
    }
}

/// The fixed settings of a repeat.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RepeatSpec {
    /// Explore plus exploit trials.
    pub trials: u64,
    /// Trials per metrics row (at least 1).
    pub metrics_interval: u64,
    /// The environment's optimum for the run's `t_drop`, if known.
    pub optimum: Option<Optimum>,
    /// Consecutive optimal static trials that make a solution stable (paper: 50).
    pub stability_run: u64,
    /// Relative tolerance for "reached the optimum" (0.05 = within 5%).
    pub optimum_tolerance: f64,
}

impl RepeatSpec {
    /// The paper's settings: 50 consecutive static trials, within 5%.
    pub fn new(trials: u64, metrics_interval: u64, optimum: Option<Optimum>) -> Self {
        Self {
            trials,
            metrics_interval: metrics_interval.max(1),
            optimum,
            stability_run: 50,
            optimum_tolerance: 0.05,
        }
    }
}

/// Running sums over the current metrics window.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
struct Window {
    exploit_trials: u64,
    exploit_macro: u64,
    exploit_agent: u64,
    switches: u64,
    static_trials: u64,
    #[serde(default)]
    covering_failures: u64,
    #[serde(default)]
    empty_match_sets: u64,
    static_macro: u64,
    static_agent: u64,
}

impl Window {
    /// Add a trial's covering failures and empty match sets.
    fn count_covering(&mut self, s: &TrialStats) {
        self.covering_failures += s.covering_failures;
        self.empty_match_sets += s.empty_match_sets;
    }
}

/// Everything of a repeat that is not the engine: with the engine's own
/// state, a checkpoint from which a resumed repeat is bit-identical.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Progress {
    /// Trials done (explore and exploit).
    pub trial: u64,
    window: Window,
    /// Consecutive optimal static trials so far.
    pub static_run: u64,
    /// The stability trial, once reached.
    pub stability_trial: Option<u64>,
    /// The first row trial whose exploit macro steps were within tolerance of the optimum.
    pub optimum_trial: Option<u64>,
    /// Every row produced so far.
    pub rows: Vec<MetricsRow>,
}

impl Progress {
    /// A repeat that has not started.
    pub fn new() -> Self {
        Self {
            trial: 0,
            window: Window::default(),
            static_run: 0,
            stability_trial: None,
            optimum_trial: None,
            rows: Vec::new(),
        }
    }

    /// Mean exploit macro steps of the current (unfinished) window, if it has any.
    pub fn window_macro_steps(&self) -> Option<f64> {
        (self.window.exploit_trials > 0)
            .then(|| self.window.exploit_macro as f64 / self.window.exploit_trials as f64)
    }
}

impl Default for Progress {
    fn default() -> Self {
        Self::new()
    }
}

/// One repeat: an engine, its schedule and its progress.
#[derive(Debug)]
pub struct Repeat<E> {
    engine: E,
    spec: RepeatSpec,
    progress: Progress,
}

impl<E: Engine> Repeat<E> {
    /// A repeat from the start.
    pub fn new(engine: E, spec: RepeatSpec) -> Self {
        Self::resume(engine, spec, Progress::new())
    }

    /// A repeat continuing from saved progress; `engine` must be the engine
    /// restored from the same checkpoint.
    pub fn resume(engine: E, spec: RepeatSpec, progress: Progress) -> Self {
        Self {
            engine,
            spec,
            progress,
        }
    }

    /// Whether every trial has run.
    pub fn is_done(&self) -> bool {
        self.progress.trial >= self.spec.trials
    }

    /// The engine.
    pub fn engine(&self) -> &E {
        &self.engine
    }

    /// The progress (for checkpoints and progress bars).
    pub fn progress(&self) -> &Progress {
        &self.progress
    }

    /// The settings.
    pub fn spec(&self) -> &RepeatSpec {
        &self.spec
    }

    /// Run the next trial (and its static trial after an exploit trial).
    /// Returns the metrics row if this trial closed a metrics window;
    /// `elapsed_s` is the wall time the caller measured, stored in that row.
    /// Does nothing and returns `None` once the repeat is done.
    ///
    /// # Errors
    /// The engine's error; the repeat is then unchanged since the last
    /// completed trial only if the engine's failure left it so.
    pub fn run_trial(&mut self, elapsed_s: f64) -> Result<Option<MetricsRow>, E::Error> {
        if self.is_done() {
            return Ok(None);
        }
        let trial = self.progress.trial + 1;
        let explore = trial % 2 == 1;
        if explore {
            let s = self.engine.run_trial(TrialMode::Explore)?;
            self.progress.window.count_covering(&s);
        } else {
            let s = self.engine.run_trial(TrialMode::Exploit)?;
            let w = &mut self.progress.window;
            w.count_covering(&s);
            w.exploit_trials += 1;
            w.exploit_macro += s.macro_steps;
            w.exploit_agent += s.agent_steps;
            w.switches += s.action_switches;
            if self.engine.has_static_start() {
                let st = self.engine.run_trial(TrialMode::Static)?;
                self.record_static(trial, st);
            }
        }
        self.progress.trial = trial;
        if trial.is_multiple_of(self.spec.metrics_interval) || trial == self.spec.trials {
            Ok(Some(self.close_window(elapsed_s)))
        } else {
            Ok(None)
        }
    }

    fn record_static(&mut self, trial: u64, st: TrialStats) {
        let w = &mut self.progress.window;
        w.static_trials += 1;
        w.count_covering(&st);
        w.static_macro += st.macro_steps;
        w.static_agent += st.agent_steps;
        let target = self
            .spec
            .optimum
            .as_ref()
            .and_then(|o| o.static_macro_steps)
            .map(f64::ceil);
        let Some(target) = target else { return };
        if st.macro_steps as f64 <= target {
            self.progress.static_run += 1;
        } else {
            self.progress.static_run = 0;
        }
        if self.progress.stability_trial.is_none()
            && self.progress.static_run >= self.spec.stability_run
        {
            self.progress.stability_trial = Some(trial);
        }
    }

    fn close_window(&mut self, elapsed_s: f64) -> MetricsRow {
        let w = std::mem::take(&mut self.progress.window);
        let mean = |sum: u64, n: u64| if n == 0 { 0.0 } else { sum as f64 / n as f64 };
        let static_mean = |sum: u64| (w.static_trials > 0).then(|| mean(sum, w.static_trials));
        let p = self.engine.summary();
        let row = MetricsRow {
            trial: self.progress.trial,
            exploit_macro_steps: mean(w.exploit_macro, w.exploit_trials),
            exploit_agent_steps: mean(w.exploit_agent, w.exploit_trials),
            static_macro_steps: static_mean(w.static_macro),
            static_agent_steps: static_mean(w.static_agent),
            macroclassifiers: p.macroclassifiers,
            numerosity: p.numerosity,
            hidden_neurons: p.hidden_neurons,
            connected_hidden_neurons: p.connected_hidden_neurons,
            connectivity: p.connectivity,
            mu: p.mu,
            tau: p.tau,
            psi: p.psi,
            omega: p.omega,
            mean_error: p.mean_error,
            action_switches: mean(w.switches, w.exploit_trials),
            covering_failures: w.covering_failures,
            empty_match_sets: w.empty_match_sets,
            elapsed_s,
        };
        if self.progress.optimum_trial.is_none() && w.exploit_trials > 0 {
            if let Some(o) = &self.spec.optimum {
                if row.exploit_macro_steps <= o.macro_steps * (1.0 + self.spec.optimum_tolerance) {
                    self.progress.optimum_trial = Some(row.trial);
                }
            }
        }
        self.progress.rows.push(row);
        row
    }

    /// Split into the engine and the progress (to save or inspect them).
    pub fn into_parts(self) -> (E, Progress) {
        (self.engine, self.progress)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A scripted engine: exploit macro steps from a list, static macro
    /// steps from another.
    #[derive(Debug)]
    struct Script {
        exploit: Vec<u64>,
        statics: Vec<u64>,
        has_static: bool,
        modes: Vec<TrialMode>,
    }

    impl Engine for Script {
        type Error = std::convert::Infallible;
        fn run_trial(&mut self, mode: TrialMode) -> Result<TrialStats, Self::Error> {
            self.modes.push(mode);
            let n = self.modes.iter().filter(|&&m| m == mode).count() - 1;
            let m = match mode {
                TrialMode::Explore => 7,
                TrialMode::Exploit => self.exploit.get(n).copied().unwrap_or(1),
                TrialMode::Static => self.statics.get(n).copied().unwrap_or(1),
            };
            Ok(TrialStats {
                macro_steps: m,
                agent_steps: 10 * m,
                action_switches: 1,
                covering_failures: u64::from(mode == TrialMode::Explore),
                empty_match_sets: 2,
            })
        }
        fn has_static_start(&self) -> bool {
            self.has_static
        }
        fn summary(&self) -> PopulationSummary {
            PopulationSummary {
                macroclassifiers: self.modes.len(),
                ..Default::default()
            }
        }
    }

    fn optimum(macro_steps: f64, static_macro: Option<f64>) -> Optimum {
        Optimum {
            agent_steps: 10.0,
            macro_steps,
            static_macro_steps: static_macro,
            static_agent_steps: None,
            method: "test".into(),
        }
    }

    fn script(exploit: Vec<u64>, statics: Vec<u64>, has_static: bool) -> Script {
        Script {
            exploit,
            statics,
            has_static,
            modes: Vec::new(),
        }
    }

    #[test]
    fn schedule_alternates_and_adds_static_after_exploit() {
        let mut r = Repeat::new(script(vec![], vec![], true), RepeatSpec::new(4, 2, None));
        while !r.is_done() {
            r.run_trial(0.0).unwrap();
        }
        use TrialMode::*;
        assert_eq!(
            r.engine().modes,
            vec![Explore, Exploit, Static, Explore, Exploit, Static]
        );
    }

    #[test]
    fn window_means_cover_the_interval_exploit_trials() {
        // interval 4: exploit trials 2 and 4, then 6 and 8.
        let mut r = Repeat::new(
            script(vec![2, 4, 10, 20], vec![3, 5, 1, 1], true),
            RepeatSpec::new(8, 4, None),
        );
        let rows: Vec<_> = (0..8).filter_map(|_| r.run_trial(1.5).unwrap()).collect();
        assert_eq!(rows.len(), 2);
        assert_eq!(rows[0].trial, 4);
        assert_eq!(rows[0].exploit_macro_steps, 3.0);
        assert_eq!(rows[0].exploit_agent_steps, 30.0);
        assert_eq!(rows[0].static_macro_steps, Some(4.0));
        assert_eq!(rows[0].action_switches, 1.0);
        assert_eq!(rows[1].exploit_macro_steps, 15.0);
        assert_eq!(rows[1].static_macro_steps, Some(1.0));
        assert_eq!(rows[1].elapsed_s, 1.5);
        assert_eq!(r.progress().rows, rows);
        // Covering is summed over every trial of the window: the script
        // reports one failure per explore trial and two empty match sets
        // per trial of any kind (2 explore, 2 exploit, 2 static).
        assert_eq!(rows[0].covering_failures, 2);
        assert_eq!(rows[0].empty_match_sets, 12);
        assert_eq!(rows[0].value("empty_match_sets"), Some(12.0));
    }

    #[test]
    fn no_static_start_gives_empty_static_columns() {
        let mut r = Repeat::new(script(vec![], vec![], false), RepeatSpec::new(4, 2, None));
        let row = (0..4)
            .filter_map(|_| r.run_trial(0.0).unwrap())
            .last()
            .unwrap();
        assert_eq!(row.static_macro_steps, None);
        assert_eq!(row.value("static_macro_steps"), None);
        assert_eq!(r.progress().stability_trial, None);
    }

    #[test]
    fn stability_needs_a_full_run_of_optimal_static_trials() {
        // Optimum 1.2 -> ceil 2. Static trials: 3 optimal, one miss, then 5 optimal.
        let statics = vec![1, 2, 2, 3, 1, 1, 2, 1, 2, 9];
        let mut spec = RepeatSpec::new(20, 10, Some(optimum(1.0, Some(1.2))));
        spec.stability_run = 5;
        let mut r = Repeat::new(script(vec![], statics, true), spec);
        while !r.is_done() {
            r.run_trial(0.0).unwrap();
        }
        // Static trial 9 (after exploit trial 18) completes the run of 5.
        assert_eq!(r.progress().stability_trial, Some(18));
    }

    #[test]
    fn stability_is_none_without_a_static_optimum() {
        let mut r = Repeat::new(
            script(vec![], vec![], true),
            RepeatSpec::new(200, 10, Some(optimum(1.0, None))),
        );
        while !r.is_done() {
            r.run_trial(0.0).unwrap();
        }
        assert_eq!(r.progress().stability_trial, None);
    }

    #[test]
    fn optimum_trial_is_the_first_window_within_tolerance() {
        // Optimum 2.0: within 5% means <= 2.1. Windows of 2 exploit trials.
        let exploit = vec![5, 5, 3, 2, 2, 2, 1, 1];
        let mut r = Repeat::new(
            script(exploit, vec![], false),
            RepeatSpec::new(16, 4, Some(optimum(2.0, None))),
        );
        let rows: Vec<_> = (0..16).filter_map(|_| r.run_trial(0.0).unwrap()).collect();
        assert_eq!(
            rows.iter()
                .map(|r| r.exploit_macro_steps)
                .collect::<Vec<_>>(),
            vec![5.0, 2.5, 2.0, 1.0]
        );
        assert_eq!(r.progress().optimum_trial, Some(12));
    }

    #[test]
    fn a_last_partial_window_still_gives_a_row() {
        let mut r = Repeat::new(script(vec![], vec![], false), RepeatSpec::new(5, 4, None));
        let rows: Vec<_> = (0..10).filter_map(|_| r.run_trial(0.0).unwrap()).collect();
        assert_eq!(rows.iter().map(|r| r.trial).collect::<Vec<_>>(), vec![4, 5]);
    }

    #[test]
    fn resuming_from_progress_continues_identically() {
        let exploit: Vec<u64> = (0..50).map(|i| 1 + (i * 7 % 5)).collect();
        let statics: Vec<u64> = (0..50).map(|i| 1 + (i * 3 % 2)).collect();
        let spec = RepeatSpec::new(100, 10, Some(optimum(1.5, Some(1.0))));
        let mut full = Repeat::new(script(exploit.clone(), statics.clone(), true), spec.clone());
        while !full.is_done() {
            full.run_trial(0.0).unwrap();
        }
        let mut half = Repeat::new(script(exploit, statics, true), spec.clone());
        for _ in 0..37 {
            half.run_trial(0.0).unwrap();
        }
        let (engine, progress) = half.into_parts();
        let json = serde_json::to_string(&progress).unwrap();
        let progress: Progress = serde_json::from_str(&json).unwrap();
        let mut resumed = Repeat::resume(engine, spec, progress);
        while !resumed.is_done() {
            resumed.run_trial(0.0).unwrap();
        }
        assert_eq!(resumed.progress(), full.progress());
    }
}
