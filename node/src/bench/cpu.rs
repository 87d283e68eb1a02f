//! Where the CPU time of a timed run goes: per thread of this process and for
//! a child process, from Linux's `/proc` (user + system time). On a machine
//! with as many busy threads as cores, a reader's decoding is time the
//! simulation does not get; these figures say how much.

use std::collections::{BTreeMap, BTreeSet};

/// Clock ticks per second of `/proc/*/stat` (USER_HZ, 100 on every Linux ABI).
const TICKS_PER_S: f64 = 100.0;

/// CPU seconds used so far by each thread of this process, by thread id
/// (empty where `/proc` is not there).
pub fn per_thread() -> BTreeMap<u32, f64> {
    tasks()
        .filter_map(|(tid, path)| Some((tid, stat_cpu_s(&std::fs::read_to_string(path.join("stat")).ok()?)?)))
        .collect()
}

/// The ids of this process's threads now.
pub fn thread_ids() -> BTreeSet<u32> {
    tasks().map(|(tid, _)| tid).collect()
}

/// This process's threads: id and `/proc` directory.
fn tasks() -> impl Iterator<Item = (u32, std::path::PathBuf)> {
    std::fs::read_dir("/proc/self/task").into_iter().flatten().filter_map(|task| {
        let task = task.ok()?;
        Some((task.file_name().to_str()?.parse().ok()?, task.path()))
    })
}

/// CPU seconds used so far by process `pid` (all its threads), if it runs.
pub fn of_process(pid: u32) -> Option<f64> {
    stat_cpu_s(&std::fs::read_to_string(format!("/proc/{pid}/stat")).ok()?)
}

/// utime + stime of a `stat` line, in seconds. The command name may hold
/// spaces and parentheses, so the fields are counted from its last ')'.
fn stat_cpu_s(stat: &str) -> Option<f64> {
    let rest = &stat[stat.rfind(')')? + 1..];
    let mut fields = rest.split_whitespace().skip(11);
    let user: f64 = fields.next()?.parse().ok()?;
    let system: f64 = fields.next()?.parse().ok()?;
    Some((user + system) / TICKS_PER_S)
}

/// CPU seconds each thread used between two [`per_thread`] snapshots
/// (threads started in between count from zero).
pub fn used_between(before: &BTreeMap<u32, f64>, after: &BTreeMap<u32, f64>) -> BTreeMap<u32, f64> {
    after.iter().map(|(tid, s)| (*tid, s - before.get(tid).copied().unwrap_or(0.0))).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_stat_line_is_read_past_a_command_name_with_spaces_and_parentheses() {
        let line = "4242 (RustDDS (x) loop) S 1 2 3 4 5 6 7 8 9 10 250 50 0 0 20 0 1 0";
        assert_eq!(stat_cpu_s(line), Some(3.0));
    }

    #[test]
    fn a_busy_thread_of_this_process_is_seen_using_cpu() {
        let before = per_thread();
        assert!(!before.is_empty(), "no /proc/self/task here");
        let busiest = std::thread::spawn(move || {
            let start = std::time::Instant::now();
            let mut x = 0u64;
            while start.elapsed().as_millis() < 300 {
                x = x.wrapping_mul(6364136223846793005).wrapping_add(1);
            }
            std::hint::black_box(x);
            let after = per_thread();
            let used = used_between(&before, &after);
            // The spinning thread is the one that used most since `before`.
            used.into_iter().max_by(|a, b| a.1.total_cmp(&b.1))
        })
        .join()
        .unwrap();
        let (_, seconds) = busiest.unwrap();
        assert!(seconds >= 0.1, "{seconds} s");
    }
}
