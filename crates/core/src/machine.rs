//! What a benchmark ran on — the CPU model and the number of CPUs — as far as the OS tells
//! without extra crates (Linux's `/proc/cpuinfo`; "unknown" elsewhere).

use serde::Serialize;

/// Machine facts every benchmark prints next to its figures.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct MachineInfo {
    /// Logical CPUs available to this process.
    pub nproc: usize,
    /// CPU model from /proc/cpuinfo, or `unknown`.
    pub cpu: String,
}

impl MachineInfo {
    /// Reads the facts of this machine.
    pub fn read() -> Self {
        Self { nproc: available_cpus(), cpu: cpu_model().unwrap_or_else(|| "unknown".into()) }
    }
}

/// Logical CPUs this process may use (1 when the OS does not say).
pub fn available_cpus() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}

/// The CPU model: the first `model name` entry of /proc/cpuinfo; `None` where there is none.
pub fn cpu_model() -> Option<String> {
    cpu_model_in(&std::fs::read_to_string("/proc/cpuinfo").ok()?)
}

/// The `processor` entries of /proc/cpuinfo: every online CPU, also those this process may not
/// use; `None` where there is no such file.
pub fn cpuinfo_processors() -> Option<usize> {
    Some(processors_in(&std::fs::read_to_string("/proc/cpuinfo").ok()?))
}

fn cpu_model_in(cpuinfo: &str) -> Option<String> {
    let line = cpuinfo.lines().find(|l| l.starts_with("model name"))?;
    line.split(':').nth(1).map(|s| s.trim().to_string())
}

fn processors_in(cpuinfo: &str) -> usize {
    cpuinfo.lines().filter(|l| l.starts_with("processor")).count()
}

#[cfg(test)]
mod tests {
    use super::*;

    const CPUINFO: &str = "processor\t: 0\nvendor_id\t: GenuineIntel\nmodel name\t: Intel(R) Xeon(R) CPU @ 2.20GHz\n\nprocessor\t: 1\nmodel name\t: Intel(R) Xeon(R) CPU @ 2.20GHz\n";

    #[test]
    fn reads_the_first_model_name_and_counts_processors() {
        assert_eq!(cpu_model_in(CPUINFO).as_deref(), Some("Intel(R) Xeon(R) CPU @ 2.20GHz"));
        assert_eq!(processors_in(CPUINFO), 2);
        assert_eq!(cpu_model_in("processor\t: 0\n"), None);
        assert!(available_cpus() >= 1);
    }
}
