//! Pacing: how a simulation spaces its control periods in wall-clock time.
//!
//! Unpaced, the ticks run back to back, so the controller's code and data
//! stay in the caches from one tick to the next. A real 1 kHz loop spends
//! most of each period waiting, and what it finds in the caches when it
//! wakes depends on how it waits: a thread that sleeps gives the core to
//! whatever else runs there; one that spins keeps it. Pacing reproduces
//! both, so the tick times of a paced run are those of a deployed loop on
//! the same machine, not of a benchmark loop.

use std::time::{Duration, Instant};

/// The waiting strategy between control periods.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Pace {
    /// Back to back, as fast as the machine goes (the default).
    #[default]
    Free,
    /// Each tick starts on its period, the thread sleeping until then.
    Sleep,
    /// Each tick starts on its period, the thread spinning until then.
    Spin,
}

impl Pace {
    /// Every pace, in the order of the docs.
    pub const ALL: [Pace; 3] = [Pace::Free, Pace::Sleep, Pace::Spin];

    /// The command line's spelling.
    pub fn name(self) -> &'static str {
        match self {
            Pace::Free => "free",
            Pace::Sleep => "sleep",
            Pace::Spin => "spin",
        }
    }

    /// From the command line's spelling, or `None`.
    pub fn parse(name: &str) -> Option<Pace> {
        Pace::ALL.into_iter().find(|p| p.name() == name)
    }
}

/// The wall clock of one paced run: tick k is due at k periods after the start.
pub struct Clock {
    pace: Pace,
    start: Instant,
    period: f64,
}

impl Clock {
    /// A clock for ticks of `period` seconds at `pace`.
    pub fn start(pace: Pace, period: f64) -> Clock {
        Clock {
            pace,
            start: Instant::now(),
            period,
        }
    }

    /// Returns when tick `k` is due (at once when it is late or the run is free).
    pub fn wait_for(&self, k: usize) {
        if self.pace == Pace::Free {
            return;
        }
        let due = self.start + Duration::from_secs_f64(k as f64 * self.period);
        loop {
            let now = Instant::now();
            if now >= due {
                return;
            }
            match self.pace {
                Pace::Sleep => std::thread::sleep(due - now),
                _ => std::hint::spin_loop(),
            }
        }
    }
}
