//! CPU and memory of the launcher and the vehicle processes (each with its child processes,
//! such as the detector), from `/proc`: CPU seconds used and the largest resident set seen.

use std::collections::BTreeMap;

use serde::Serialize;

/// One process tree's use so far.
#[derive(Debug, Clone, Copy, Default, Serialize)]
pub(crate) struct Use {
    /// CPU seconds (user + system) of every incarnation seen.
    pub(crate) cpu_s: f64,
    /// The largest resident set seen, MiB (the process and its children together).
    pub(crate) max_rss_mib: f64,
}

/// Samples process trees by name; a tree whose pid changes (a restart) adds up.
#[derive(Debug, Default)]
pub(crate) struct Sampler {
    /// Per name: the use of earlier incarnations, and the latest sample of the current one.
    trees: BTreeMap<String, (Use, Option<u32>, f64)>,
}

impl Sampler {
    /// Sample the tree rooted at `pid` as `name`.
    pub(crate) fn sample(&mut self, name: &str, pid: Option<u32>) {
        let Some(pid) = pid else { return };
        let (mut cpu, mut rss) = (0.0, 0.0);
        for p in std::iter::once(pid).chain(children(pid)) {
            if let Some((c, r)) = stat(p) {
                cpu += c;
                rss += r;
            }
        }
        let entry = self.trees.entry(name.to_string()).or_insert((Use::default(), None, 0.0));
        if entry.1 != Some(pid) {
            entry.0.cpu_s += entry.2;
            entry.2 = 0.0;
            entry.1 = Some(pid);
        }
        // The children's CPU leaves the sum when they end: keep the largest seen.
        entry.2 = entry.2.max(cpu);
        entry.0.max_rss_mib = entry.0.max_rss_mib.max(rss);
    }

    /// Every tree's use so far.
    pub(crate) fn totals(&self) -> BTreeMap<String, Use> {
        self.trees.iter().map(|(k, (u, _, cur))| (k.clone(), Use { cpu_s: u.cpu_s + cur, ..*u })).collect()
    }
}

/// The pids whose parent is `pid`.
pub(crate) fn children(pid: u32) -> Vec<u32> {
    let Ok(dir) = std::fs::read_dir("/proc") else { return Vec::new() };
    dir.filter_map(|e| e.ok()?.file_name().to_str()?.parse::<u32>().ok()).filter(|p| parent(*p) == Some(pid)).collect()
}

fn parent(pid: u32) -> Option<u32> {
    let s = std::fs::read_to_string(format!("/proc/{pid}/stat")).ok()?;
    let ppid = fields_after_name(&s).nth(1)?.parse().ok();
    ppid
}

/// CPU seconds and resident MiB of `pid`.
fn stat(pid: u32) -> Option<(f64, f64)> {
    let s = std::fs::read_to_string(format!("/proc/{pid}/stat")).ok()?;
    let f: Vec<&str> = fields_after_name(&s).collect();
    // After the name: state(0) ppid(1) … utime(11) stime(12) … rss(21), in pages.
    let ticks: f64 = f.get(11)?.parse::<f64>().ok()? + f.get(12)?.parse::<f64>().ok()?;
    let pages: f64 = f.get(21)?.parse().ok()?;
    // SAFETY: sysconf has no preconditions.
    let (hz, page) = unsafe { (libc::sysconf(libc::_SC_CLK_TCK), libc::sysconf(libc::_SC_PAGESIZE)) };
    Some((ticks / hz.max(1) as f64, pages * page.max(1) as f64 / (1024.0 * 1024.0)))
}

/// The fields of a `/proc/<pid>/stat` line after the parenthesised command name.
fn fields_after_name(s: &str) -> impl Iterator<Item = &str> {
    s.rfind(')').map_or("", |i| &s[i + 1..]).split_whitespace()
}

/// The command line of `pid`, its arguments joined by spaces.
pub(crate) fn cmdline(pid: u32) -> String {
    std::fs::read(format!("/proc/{pid}/cmdline"))
        .map(|b| b.split(|c| *c == 0).map(|a| String::from_utf8_lossy(a).into_owned()).collect::<Vec<_>>().join(" "))
        .unwrap_or_default()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn this_process_uses_cpu_and_memory() {
        let mut s = Sampler::default();
        let me = std::process::id();
        // Burn CPU until the kernel's own clock of this process shows 300 ms, well over the
        // 10 ms tick `/proc/<pid>/stat` counts in.
        let cpu_now = || {
            let mut t = libc::timespec { tv_sec: 0, tv_nsec: 0 };
            // SAFETY: `t` is a valid timespec for the call to write.
            unsafe { libc::clock_gettime(libc::CLOCK_PROCESS_CPUTIME_ID, &mut t) };
            t.tv_sec as f64 + t.tv_nsec as f64 * 1e-9
        };
        let start = cpu_now();
        let mut x = 0u64;
        while cpu_now() - start < 0.3 {
            for i in 0..1_000_000u64 {
                x = x.wrapping_mul(31).wrapping_add(i);
            }
        }
        std::hint::black_box(x);
        s.sample("me", Some(me));
        let u = s.totals()["me"];
        assert!(u.cpu_s > 0.0 && u.max_rss_mib > 1.0, "{u:?}");
        assert!(cmdline(me).contains("glide"), "{}", cmdline(me));
    }
}
