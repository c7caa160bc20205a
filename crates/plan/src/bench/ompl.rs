//! The C++ OMPL baseline of `ferrobot bench sample`: a small driver (`benches/ompl/env_bench.cpp`,
//! embedded in this crate) compiled with g++ against the system's OMPL (`pkg-config ompl`, e.g.
//! Debian's libompl-dev) the first time it is needed, then run once per planner; it prints one
//! JSON object with every run's figures.
//!
//! Building needs `pkg-config`, `libompl-dev` and `g++`; without them [`OmplDriver::build`]
//! answers [`PlanError::BaselineUnavailable`] with what to install, so a benchmark can still
//! report our side.

use crate::PlanError;
use crate::sampling::OmplAppProblem;
use serde::Deserialize;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::Arc;

/// The driver's C++ source, embedded so the binary needs no checkout to build it.
pub const DRIVER_SOURCE: &str = include_str!("../../benches/ompl/env_bench.cpp");

/// One run of the driver as it reports it.
#[derive(Debug, Clone, PartialEq, Deserialize)]
pub struct DriverRun {
    /// Whether `solve()` found an exact solution within the time limit.
    pub solved: bool,
    /// The planner's own time (s).
    pub solve_s: f64,
    /// `simplifySolution()` time (s).
    pub simplify_s: f64,
    /// Length of the planner's path.
    pub raw_length: f64,
    /// Length after simplification.
    pub length: f64,
    /// Whether OMPL's own check accepts the simplified path.
    pub valid: bool,
}

/// Everything one driver invocation printed.
#[derive(Debug, Clone, PartialEq, Deserialize)]
pub struct DriverOutput {
    /// The runs, in order.
    pub runs: Vec<DriverRun>,
    /// `OMPL_VERSION` of the library it was built against.
    pub ompl_version: String,
}

/// What the driver is told: the problem file it reads and the settings shared with ours.
#[derive(Debug, Clone, Copy)]
pub struct DriverInput<'a> {
    /// An OMPL grid world (`.txt`) or a planar problem written by [`export_se2`] (`.se2`).
    pub problem: &'a Path,
    /// Planning time per run (s).
    pub time_limit_s: f64,
    /// Motion-check step as a fraction of the space's extent.
    pub resolution: f64,
    /// Base seed; OMPL gets `seed + 1` (it silently turns 0 into 1).
    pub seed: u64,
}

/// The seed OMPL's `RNG::setSeed` is given for our `seed`: OMPL refuses 0, so K is passed as K + 1.
pub fn ompl_seed(seed: u64) -> u64 {
    seed.wrapping_add(1).max(1)
}

/// A compiled driver.
#[derive(Debug, Clone)]
pub struct OmplDriver {
    binary: PathBuf,
    compile_command: String,
}

/// FNV-1a of the driver's source and flags, so an edited driver is rebuilt.
fn fingerprint(text: &str) -> u64 {
    text.bytes().fold(0xcbf2_9ce4_8422_2325, |h, b| (h ^ b as u64).wrapping_mul(0x100_0000_01b3))
}

fn unavailable(reason: impl Into<String>) -> PlanError {
    PlanError::BaselineUnavailable { reason: reason.into() }
}

fn pkg_config(flag: &str) -> Result<Vec<String>, PlanError> {
    let output = Command::new("pkg-config")
        .args([flag, "ompl"])
        .output()
        .map_err(|e| unavailable(format!("pkg-config could not run ({e}); install pkg-config and libompl-dev")))?;
    if !output.status.success() {
        return Err(unavailable(format!(
            "pkg-config finds no `ompl` ({}); install libompl-dev (Debian/Ubuntu: apt-get install libompl-dev)",
            String::from_utf8_lossy(&output.stderr).trim()
        )));
    }
    Ok(String::from_utf8_lossy(&output.stdout).split_whitespace().map(str::to_string).collect())
}

/// The folder where sources, binaries and exported problems go.
fn work_dir() -> Result<PathBuf, PlanError> {
    let dir = std::env::temp_dir().join("ferrobot-ompl-bench");
    std::fs::create_dir_all(&dir).map_err(|e| unavailable(format!("{}: {e}", dir.display())))?;
    Ok(dir)
}

impl OmplDriver {
    /// Compiles the driver once per source version (the binary is kept in the temp folder,
    /// named by a hash of the source and flags). `source` replaces the embedded
    /// [`DRIVER_SOURCE`] (to try an edited driver).
    pub fn build(source: Option<&Path>) -> Result<OmplDriver, PlanError> {
        let text = match source {
            Some(path) => std::fs::read_to_string(path)
                .map_err(|e| unavailable(format!("{}: cannot read the OMPL driver source: {e}", path.display())))?,
            None => DRIVER_SOURCE.to_string(),
        };
        let cflags = pkg_config("--cflags")?;
        // Debian's ompl.pc names boost .so files that only the -dev packages install, and a
        // bogus -L; libompl.so already links boost itself, so keep flags and files that exist.
        let libs: Vec<String> = pkg_config("--libs")?
            .into_iter()
            .filter(|l| {
                if let Some(dir) = l.strip_prefix("-L") {
                    Path::new(dir).is_dir()
                } else if l.starts_with('-') {
                    true
                } else {
                    Path::new(l).exists()
                }
            })
            .collect();
        let dir = work_dir()?;
        let key = fingerprint(&format!("{text}{cflags:?}{libs:?}"));
        let binary = dir.join(format!("env_bench-{key:016x}"));
        let source_path = match source {
            Some(path) => path.to_path_buf(),
            None => {
                let path = dir.join(format!("env_bench-{key:016x}.cpp"));
                std::fs::write(&path, &text).map_err(|e| unavailable(format!("{}: {e}", path.display())))?;
                path
            }
        };
        let mut args: Vec<String> = vec!["-O2".into(), "-std=c++17".into(), source_path.display().to_string()];
        args.extend(["-o".into(), binary.display().to_string()]);
        // -std from pkg-config (c++14) would override ours; the driver needs only C++14 anyway.
        args.extend(cflags.into_iter().filter(|f| !f.starts_with("-std=")));
        args.extend(libs);
        let compile_command = format!("g++ {}", args.join(" "));
        if !binary.exists() {
            eprintln!("compiling the OMPL driver: {compile_command}");
            let output = Command::new("g++")
                .args(&args)
                .output()
                .map_err(|e| unavailable(format!("g++ could not run ({e}); install g++")))?;
            if !output.status.success() {
                return Err(unavailable(format!(
                    "compiling the OMPL driver failed: {}",
                    String::from_utf8_lossy(&output.stderr).lines().take(5).collect::<Vec<_>>().join(" | ")
                )));
            }
        }
        Ok(OmplDriver { binary, compile_command })
    }

    /// The g++ command line that built (or would have built) the binary.
    pub fn compile_command(&self) -> &str {
        &self.compile_command
    }

    /// Runs `planner` (`rrtconnect` or `rrtstar`) `runs` times on the input's problem.
    pub fn run(&self, input: &DriverInput, planner: &str, runs: usize) -> Result<DriverOutput, PlanError> {
        let output = Command::new(&self.binary)
            .arg(input.problem)
            .arg(planner)
            .arg(runs.to_string())
            .arg(input.time_limit_s.to_string())
            .arg(input.resolution.to_string())
            .arg(ompl_seed(input.seed).to_string())
            .output()
            .map_err(|e| PlanError::BaselineFailed { message: format!("running {}: {e}", self.binary.display()) })?;
        if !output.status.success() {
            return Err(PlanError::BaselineFailed {
                message: format!("the OMPL driver failed: {}", String::from_utf8_lossy(&output.stderr).trim()),
            });
        }
        serde_json::from_slice(&output.stdout)
            .map_err(|e| PlanError::BaselineFailed { message: format!("the OMPL driver printed no valid JSON: {e}") })
    }
}

/// Writes an omplapp problem's footprint triangles for the driver (`.se2` text: bounds, start,
/// goal, then the robot's and the world's triangles, one per line as 6 numbers) into the temp
/// folder and returns its path; the caller removes it when done.
pub fn export_se2(app: &OmplAppProblem) -> Result<PathBuf, PlanError> {
    use std::fmt::Write as _;
    let mut text = String::new();
    let [x0, x1, y0, y1] = app.bounds();
    let (s, g) = (app.start(), app.goal());
    // Writing to a String cannot fail.
    let _ = writeln!(text, "bounds {x0:?} {x1:?} {y0:?} {y1:?}");
    let _ = writeln!(text, "start {:?} {:?} {:?}", s.x, s.y, s.theta);
    let _ = writeln!(text, "goal {:?} {:?} {:?}", g.x, g.y, g.theta);
    for (label, triangles) in [("robot", app.robot_triangles()), ("world", app.world_triangles())] {
        let _ = writeln!(text, "{label} {}", triangles.len());
        for t in triangles {
            let _ =
                writeln!(text, "{:?} {:?} {:?} {:?} {:?} {:?}", t[0][0], t[0][1], t[1][0], t[1][1], t[2][0], t[2][1]);
        }
    }
    let dir = std::env::temp_dir().join("ferrobot-ompl-bench");
    let io = |path: &Path, e: std::io::Error| PlanError::Io { path: path.to_path_buf(), source: Arc::new(e) };
    std::fs::create_dir_all(&dir).map_err(|e| io(&dir, e))?;
    let path = dir.join(format!("{}-{}.se2", app.name(), std::process::id()));
    std::fs::write(&path, text).map_err(|e| io(&path, e))?;
    Ok(path)
}
