//! Per-stage timing: wall time, runs and items, printed as a table or serialized to JSON.

use std::time::Duration;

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

/// Counters of every stage, indexed by [`StageId`].
#[derive(Debug, Clone, PartialEq)]
pub struct Profile {
    stats: Vec<StageStats>,
}

impl Default for Profile {
    fn default() -> Self {
        Profile {
            stats: vec![StageStats::default(); StageId::ALL.len()],
        }
    }
}

impl Profile {
    /// The counters of one stage.
    pub fn stats(&self, stage: StageId) -> StageStats {
        self.stats[stage.index()]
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
        struct Row {
            stage: &'static str,
            runs: u32,
            total_seconds: f64,
            last_seconds: f64,
            share: f64,
            items: u64,
            items_per_second: f64,
            threads: usize,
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
        }
        write!(f, "{:<20} {:>5} {:>11.3}", "total", "", total * 1e3)
    }
}
