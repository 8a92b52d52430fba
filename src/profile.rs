//! Per-stage timing: wall time, runs and items, and the named parts (phases) of a stage's
//! last run, printed as a table or serialized to JSON.

use std::time::{Duration, Instant};

use crate::stage::StageId;

/// Counters of one stage.
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize)]
pub struct StageStats {
    /// How many times the stage ran.
    pub runs: u32,
    /// Total wall time over all runs.
    #[serde(serialize_with = "seconds")]
    pub total: Duration,
    /// Wall time of the last run.
    #[serde(serialize_with = "seconds")]
    pub last: Duration,
    /// Items processed by the last run.
    pub n_items: u64,
    /// Threads of the pool the last run used.
    pub threads: usize,
}

fn seconds<S: serde::Serializer>(d: &Duration, s: S) -> Result<S::Ok, S::Error> {
    s.serialize_f64(d.as_secs_f64())
}

/// Wall time of one named part of a stage's run ([`crate::stage::StageReport::phases`]), e.g.
/// the optimisation passes of `extract_bezier`.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Phase {
    /// What the part does, e.g. `"optimisation passes"`.
    #[serde(rename = "phase")]
    pub name: &'static str,
    /// Its wall time, summed over the laps of that name.
    #[serde(rename = "seconds", serialize_with = "seconds")]
    pub wall: Duration,
}

/// Times the parts of a stage: each [`PhaseClock::lap`] adds the time since the previous lap
/// (or since [`PhaseClock::start`]) to the phase of that name; the phases keep the order of
/// their first lap.
#[derive(Debug, Clone)]
pub struct PhaseClock {
    last: Instant,
    phases: Vec<Phase>,
}

impl PhaseClock {
    /// A clock whose first lap starts now.
    pub fn start() -> PhaseClock {
        PhaseClock {
            last: Instant::now(),
            phases: Vec::new(),
        }
    }

    /// Adds the time since the last lap to phase `name`.
    pub fn lap(&mut self, name: &'static str) {
        let now = Instant::now();
        let wall = now - self.last;
        self.last = now;
        match self.phases.iter_mut().find(|p| p.name == name) {
            Some(p) => p.wall += wall,
            None => self.phases.push(Phase { name, wall }),
        }
    }

    /// The phases timed so far.
    pub fn into_phases(self) -> Vec<Phase> {
        self.phases
    }
}

/// Counters of every stage, indexed by [`StageId`].
#[derive(Debug, Clone, PartialEq)]
pub struct Profile {
    stats: Vec<StageStats>,
    /// Per stage: the phases of its last run.
    phases: Vec<Vec<Phase>>,
}

impl Default for Profile {
    fn default() -> Self {
        Profile {
            stats: vec![StageStats::default(); StageId::ALL.len()],
            phases: vec![Vec::new(); StageId::ALL.len()],
        }
    }
}

impl Profile {
    /// The counters of one stage.
    pub fn stats(&self, stage: StageId) -> StageStats {
        self.stats[stage.index()]
    }

    /// The phases of the stage's last run (empty for a stage that times none).
    pub fn phases(&self, stage: StageId) -> &[Phase] {
        &self.phases[stage.index()]
    }

    /// Records the phases of the stage's last run.
    pub fn record_phases(&mut self, stage: StageId, phases: Vec<Phase>) {
        self.phases[stage.index()] = phases;
    }

    /// Records one run.
    pub fn record(&mut self, stage: StageId, wall: Duration, n_items: u64, threads: usize) {
        let s = &mut self.stats[stage.index()];
        s.runs += 1;
        s.total += wall;
        s.last = wall;
        s.n_items = n_items;
        s.threads = threads;
    }

    /// Sum of the total wall times of all stages.
    pub fn total(&self) -> Duration {
        self.stats.iter().map(|s| s.total).sum()
    }

    /// Rows `(stage, stats)` in pipeline order.
    pub fn rows(&self) -> impl Iterator<Item = (StageId, StageStats)> + '_ {
        StageId::ALL.iter().map(|&id| (id, self.stats[id.index()]))
    }
}

impl serde::Serialize for Profile {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        #[derive(serde::Serialize)]
        struct Row<'a> {
            stage: &'static str,
            runs: u32,
            total_seconds: f64,
            last_seconds: f64,
            share: f64,
            items: u64,
            items_per_second: f64,
            threads: usize,
            phases: &'a [Phase],
        }
        let total = self.total().as_secs_f64();
        let rows: Vec<Row> = self
            .rows()
            .map(|(id, st)| Row {
                stage: id.name(),
                runs: st.runs,
                total_seconds: st.total.as_secs_f64(),
                last_seconds: st.last.as_secs_f64(),
                share: if total > 0.0 {
                    st.total.as_secs_f64() / total
                } else {
                    0.0
                },
                items: st.n_items,
                items_per_second: if st.last.as_secs_f64() > 0.0 {
                    st.n_items as f64 / st.last.as_secs_f64()
                } else {
                    0.0
                },
                threads: st.threads,
                phases: self.phases(id),
            })
            .collect();
        rows.serialize(s)
    }
}

impl std::fmt::Display for Profile {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let total = self.total().as_secs_f64();
        writeln!(
            f,
            "{:<20} {:>5} {:>11} {:>7} {:>11} {:>13} {:>7}",
            "stage", "runs", "wall [ms]", "share", "items", "items/s", "threads"
        )?;
        for (id, st) in self.rows() {
            let wall = st.total.as_secs_f64();
            let per_second = if st.last.as_secs_f64() > 0.0 {
                st.n_items as f64 / st.last.as_secs_f64()
            } else {
                0.0
            };
            writeln!(
                f,
                "{:<20} {:>5} {:>11.3} {:>6.1}% {:>11} {:>13.0} {:>7}",
                id.name(),
                st.runs,
                wall * 1e3,
                if total > 0.0 {
                    100.0 * wall / total
                } else {
                    0.0
                },
                st.n_items,
                per_second,
                st.threads
            )?;
            for phase in self.phases(id) {
                let w = phase.wall.as_secs_f64();
                writeln!(
                    f,
                    "  {:<18} {:>5} {:>11.3} {:>6.1}% of the stage",
                    phase.name,
                    "",
                    w * 1e3,
                    if wall > 0.0 { 100.0 * w / wall } else { 0.0 }
                )?;
            }
        }
        write!(f, "{:<20} {:>5} {:>11.3}", "total", "", total * 1e3)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn laps_of_one_name_add_up_and_keep_their_first_order() {
        let mut clock = PhaseClock::start();
        std::thread::sleep(Duration::from_millis(2));
        clock.lap("a");
        clock.lap("b");
        std::thread::sleep(Duration::from_millis(2));
        clock.lap("a");
        let phases = clock.into_phases();
        let names: Vec<&str> = phases.iter().map(|p| p.name).collect();
        assert_eq!(names, ["a", "b"]);
        assert!(phases[0].wall >= Duration::from_millis(4), "{phases:?}");
        assert!(phases[1].wall < phases[0].wall, "{phases:?}");
    }

    #[test]
    fn a_stage_row_carries_its_phases() {
        let mut p = Profile::default();
        p.record(StageId::Smooth, Duration::from_millis(10), 5, 1);
        p.record_phases(
            StageId::Smooth,
            vec![Phase {
                name: "sweeps",
                wall: Duration::from_millis(7),
            }],
        );
        let json = serde_json::to_value(&p).unwrap_or_default();
        let row = json
            .as_array()
            .and_then(|rows| rows.iter().find(|r| r["stage"] == "smooth"))
            .cloned()
            .unwrap_or_default();
        assert_eq!(row["phases"][0]["phase"], "sweeps");
        assert_eq!(row["phases"][0]["seconds"], 0.007);
        assert!(p.to_string().contains("sweeps"));
        assert!(p.phases(StageId::Pillow).is_empty());
    }
}
