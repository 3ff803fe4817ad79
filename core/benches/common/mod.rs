//! What the criterion benchmarks share: a measurement of the benchmarking thread's CPU time.

use std::time::Duration;

use criterion::measurement::{Measurement, ValueFormatter, WallTime};

/// CPU time of the benchmarking thread (user + system, from `/proc/thread-self/stat`, 10 ms
/// ticks), so that results on a shared, busy machine measure this code rather than the queue
/// for a core. Falls back to zero where `/proc` is absent (then use the wall-time results).
pub struct ThreadCpuTime {
    /// Wall time, whose formatter prints the durations.
    pub wall: WallTime,
}

fn thread_cpu_ticks() -> u64 {
    let Ok(stat) = std::fs::read_to_string("/proc/thread-self/stat") else {
        return 0;
    };
    // Fields after the command name in parentheses: state is field 3; utime 14, stime 15.
    let Some(after) = stat.rfind(')').map(|p| &stat[p + 1..]) else {
        return 0;
    };
    let fields: Vec<&str> = after.split_ascii_whitespace().collect();
    let get = |i: usize| {
        fields
            .get(i)
            .and_then(|f| f.parse::<u64>().ok())
            .unwrap_or(0)
    };
    get(11) + get(12)
}

/// Linux's `USER_HZ` (clock ticks per second of /proc times).
const TICKS_PER_SEC: u64 = 100;

impl Measurement for ThreadCpuTime {
    type Intermediate = u64;
    type Value = Duration;
    fn start(&self) -> u64 {
        thread_cpu_ticks()
    }
    fn end(&self, start: u64) -> Duration {
        let ticks = thread_cpu_ticks().saturating_sub(start);
        Duration::from_nanos(ticks * (1_000_000_000 / TICKS_PER_SEC))
    }
    fn add(&self, a: &Duration, b: &Duration) -> Duration {
        *a + *b
    }
    fn zero(&self) -> Duration {
        Duration::ZERO
    }
    fn to_f64(&self, value: &Duration) -> f64 {
        value.as_nanos() as f64
    }
    fn formatter(&self) -> &dyn ValueFormatter {
        self.wall.formatter()
    }
}
