#![allow(unsafe_code)] // The capping allocator; see the lint note in Cargo.toml.
//! Issue 17's "a bad file never takes the machine down", on stable: every fuzz target runs over
//! seeded mutants of the shipped input files (bit flips, byte edits, truncations, repeated
//! spans, huge numbers spliced over numbers) and over the inputs that once broke a reader
//! (`tests/data/regressions/TARGET/`). None may panic, and no single allocation may exceed
//! [`ALLOCATION_LIMIT`]: the global allocator below refuses it and names the target and mutant,
//! which turns a would-be 64 GB request into a test failure instead of a swapping machine.
//!
//! `FERROBOT_FUZZ_MUTANTS` (default 120 per target) and `FERROBOT_FUZZ_SECONDS` (a time budget,
//! default none) bound the run; `.ci/run` runs a longer release pass. A panicking mutant is written
//! to `CARGO_TARGET_TMPDIR/fuzz-failures/` so it can be added to the regressions;
//! `FERROBOT_FUZZ_TARGET=NAME` runs one target, and `FERROBOT_FUZZ_KEEP=1` writes each mutant to
//! `fuzz-failures/current` before running it, which after an over-limit abort is the culprit.

use ferrobot_fuzz_targets::TARGETS;
use std::alloc::{GlobalAlloc, Layout, System};
use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::{Duration, Instant};

/// The largest single allocation any reader may make on these inputs: above the biggest one a
/// stated limit allows (a `GridMap::MAX_CELLS` map is 512 MiB of cells), far below what an
/// unchecked header asks for.
const ALLOCATION_LIMIT: usize = 1 << 30;

/// The target and mutant running now, for the allocator's message.
static CURRENT_TARGET: AtomicUsize = AtomicUsize::new(usize::MAX);
static CURRENT_MUTANT: AtomicUsize = AtomicUsize::new(0);
/// The largest allocation seen per target (bytes).
static PEAK: [AtomicUsize; 32] = [const { AtomicUsize::new(0) }; 32];
/// The runs share the allocator's bookkeeping, so they take turns.
static SERIAL: Mutex<()> = Mutex::new(());

struct CappedAllocator;

// SAFETY: every call is forwarded to `System` unchanged, except that over-limit requests get a
// null pointer, which `GlobalAlloc` allows ("allocation failed").
unsafe impl GlobalAlloc for CappedAllocator {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        if !admit(layout.size()) {
            return std::ptr::null_mut();
        }
        // SAFETY: forwarded with the caller's layout.
        unsafe { System.alloc(layout) }
    }

    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        if !admit(layout.size()) {
            return std::ptr::null_mut();
        }
        // SAFETY: forwarded with the caller's layout.
        unsafe { System.alloc_zeroed(layout) }
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: `ptr` came from `System` with this layout.
        unsafe { System.dealloc(ptr, layout) }
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        if !admit(new_size) {
            return std::ptr::null_mut();
        }
        // SAFETY: forwarded unchanged.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static ALLOCATOR: CappedAllocator = CappedAllocator;

/// Records `size` against the running target; `false` (and a note on stderr, written without
/// allocating) when it is over the limit.
fn admit(size: usize) -> bool {
    let target = CURRENT_TARGET.load(Ordering::Relaxed);
    if let Some(peak) = PEAK.get(target) {
        peak.fetch_max(size, Ordering::Relaxed);
    }
    if size <= ALLOCATION_LIMIT {
        return true;
    }
    let mut buffer = [0u8; 200];
    let mut cursor = std::io::Cursor::new(&mut buffer[..]);
    let name = TARGETS.get(target).map_or("(no target)", |t| t.0);
    let mutant = CURRENT_MUTANT.load(Ordering::Relaxed);
    let _ = write!(cursor, "\nfuzz: target `{name}` mutant {mutant} asked for {size} bytes in one allocation\n");
    let written = cursor.position() as usize;
    let _ = std::io::stderr().write_all(&buffer[..written]);
    false
}

/// xorshift64*: a few lines, seeded, identical on every machine.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }

    fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }
}

/// Numbers that break readers that trust headers: 2³² + 1, 2⁶⁴ − 1, negatives, huge floats.
const HUGE: &[&str] = &[
    "4294967297",
    "18446744073709551615",
    "18446744073709551616",
    "65536",
    "99999999",
    "-1",
    "0",
    "1e308",
    "-1e308",
    "NaN",
    "inf",
    "9223372036854775807",
];

/// One to four random edits of `seed`.
fn mutate(seed: &[u8], rng: &mut Rng) -> Vec<u8> {
    let mut data = seed.to_vec();
    for _ in 0..1 + rng.below(4) {
        let len = data.len();
        match rng.below(7) {
            0 if len > 0 => {
                let at = rng.below(len);
                data[at] ^= 1 << rng.below(8);
            }
            1 if len > 0 => {
                let at = rng.below(len);
                data[at] = b"\n\r\t \"'<>/&=:;,#[]{}.-0123456789\xff\x00"[rng.below(32)];
            }
            2 => data.truncate(rng.below(len + 1)),
            3 if len > 0 => {
                let (a, b) = (rng.below(len), rng.below(len));
                data.drain(a.min(b)..a.max(b).min(a.min(b) + 64));
            }
            4 if len > 0 => {
                // Repeat a span: more rows, more elements, deeper nesting.
                let a = rng.below(len);
                let b = (a + 1 + rng.below(256)).min(len);
                let span = data[a..b].to_vec();
                for _ in 0..1 + rng.below(8) {
                    data.splice(b..b, span.iter().copied());
                }
            }
            _ => {
                // Splice a huge number over a run of digits (a header's size, an index, a count).
                let digits: Vec<usize> = (0..len).filter(|&i| data[i].is_ascii_digit()).collect();
                if digits.is_empty() {
                    continue;
                }
                let start = digits[rng.below(digits.len())];
                let end = (start..len).find(|&i| !data[i].is_ascii_digit()).unwrap_or(len);
                let number = HUGE[rng.below(HUGE.len())].as_bytes();
                data.splice(start..end, number.iter().copied());
            }
        }
    }
    data
}

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn read(path: &str) -> Vec<u8> {
    std::fs::read(root().join(path)).unwrap_or_else(|e| panic!("seed {path}: {e}"))
}

/// The real input files each target starts from.
fn seeds(target: &str) -> Vec<Vec<u8>> {
    let files: &[&str] = match target {
        "movingai_map" => &["crates/plan/tests/data/arena.map", "crates/sim/scenarios/warehouse_aisles.txt"],
        "movingai_scen" => {
            &["crates/plan/tests/data/arena.map.scen", "crates/swarm/tests/data/empty-32-32-even-10.scen"]
        }
        "ros_map_yaml" => &["fuzz/targets/tests/data/seeds/room.yaml"],
        "ros_map_image" => &["fuzz/targets/tests/data/seeds/room.pgm", "fuzz/targets/tests/data/seeds/room.png"],
        "png_map" => &["fuzz/targets/tests/data/seeds/room.png"],
        "graph_csv" => &["fuzz/targets/tests/data/seeds/roads.csv"],
        "graph_json" => &["fuzz/targets/tests/data/seeds/roads.json"],
        "ompl_grid" => &["crates/plan/tests/data/ompl/env1.txt"],
        "omplapp_cfg" => &["crates/plan/tests/data/omplapp/Maze_planar.cfg"],
        "omplapp_mesh" => &["crates/plan/tests/data/omplapp/car1_planar_robot.dae"],
        "bt_xml" => &[
            "crates/bt/tests/data/navigation2__navigate_to_pose_w_replanning_and_recovery.xml",
            "crates/bt/tests/data/BehaviorTree.CPP__t09_scripting.xml",
        ],
        "urdf" => &["crates/kin/tests/data/ur5_kinematic.urdf", "crates/kin/tests/data/arm7.urdf"],
        "kin_obstacles" => &["crates/kin/tests/data/three_rects.json"],
        "safetensors" => &["fuzz/targets/tests/data/seeds/policy.safetensors"],
        "scenario" => &["crates/sim/scenarios/pick_and_sort.yaml", "crates/sim/scenarios/open_field.yaml"],
        "swarm_points" => &["crates/swarm/tests/data/star.txt"],
        "task_command" => &["crates/task/instructions/bench.txt", "crates/task/instructions/paraphrases.txt"],
        "task_instructions" => &["crates/task/instructions/paraphrases.txt"],
        "ros_message" => &[
            "crates/ros/tests/data/cdr/laser_scan.cdr",
            "crates/ros/tests/data/cdr/odometry.cdr",
            "crates/ros/tests/data/cdr/tf_message.cdr",
            "crates/ros/tests/data/cdr/image.cdr",
            "crates/ros/tests/data/cdr/occupancy_grid.cdr",
            "crates/ros/tests/data/cdr/joint_state.cdr",
            "crates/ros/tests/data/cdr/path.cdr",
        ],
        "hand_frame" => &["fuzz/targets/tests/data/seeds/hand_frame.json"],
        other => panic!("no seeds for target `{other}`"),
    };
    let mut seeds: Vec<Vec<u8>> = files.iter().map(|f| read(f)).collect();
    if target == "task_command" {
        // One instruction per seed (without its goal label), not the whole list; every fifth
        // of the paraphrases keeps the mutation test's time in bounds.
        seeds = seeds[0]
            .split(|&b| b == b'\n')
            .chain(seeds[1].split(|&b| b == b'\n').step_by(5))
            .filter(|l| !l.is_empty() && !l.starts_with(b"#"))
            .map(|l| {
                let text = String::from_utf8_lossy(l);
                text.split("=>").next().unwrap_or_default().trim().as_bytes().to_vec()
            })
            .collect();
    }
    seeds
}

fn env_number(name: &str) -> Option<u64> {
    std::env::var(name).ok().and_then(|v| v.parse().ok())
}

/// Runs target `index` on `data`; `Err` with the panic message when it panicked.
fn run(index: usize, mutant: usize, data: &[u8]) -> Result<(), String> {
    CURRENT_TARGET.store(index, Ordering::Relaxed);
    CURRENT_MUTANT.store(mutant, Ordering::Relaxed);
    let body = TARGETS[index].1;
    let outcome = std::panic::catch_unwind(|| body(data));
    CURRENT_TARGET.store(usize::MAX, Ordering::Relaxed);
    outcome.map_err(|payload| {
        payload
            .downcast_ref::<String>()
            .cloned()
            .or_else(|| payload.downcast_ref::<&str>().map(|s| s.to_string()))
            .unwrap_or_default()
    })
}

#[test]
fn every_target_survives_seeded_mutants_of_real_files() {
    let _turn = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let mutants = env_number("FERROBOT_FUZZ_MUTANTS").unwrap_or(120) as usize;
    let budget = env_number("FERROBOT_FUZZ_SECONDS").map(Duration::from_secs);
    let started = Instant::now();
    let failures_dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("fuzz-failures");
    let mut failures = Vec::new();
    let mut ran = 0;
    assert!(TARGETS.len() <= PEAK.len());
    let only = std::env::var("FERROBOT_FUZZ_TARGET").ok();
    let keep = std::env::var_os("FERROBOT_FUZZ_KEEP").is_some();
    for (index, (name, _)) in TARGETS.iter().enumerate() {
        if only.as_ref().is_some_and(|o| o != name) {
            continue;
        }
        let seeds = seeds(name);
        // The seeds themselves must be read without trouble too.
        for (i, seed) in seeds.iter().enumerate() {
            if let Err(message) = run(index, usize::MAX - i, seed) {
                failures.push(format!("{name}: seed {i} panicked: {message}"));
            }
        }
        let mut rng = Rng(0x9E37_79B9_7F4A_7C15 ^ (index as u64 + 1));
        // Each target gets its share of the budget, so a slow one can't starve the rest.
        let share = budget.map(|b| b / TARGETS.len() as u32);
        let target_started = Instant::now();
        for mutant in 0..mutants {
            if share.is_some_and(|s| target_started.elapsed() > s) {
                break;
            }
            let seed = &seeds[rng.below(seeds.len())];
            let data = mutate(seed, &mut rng);
            ran += 1;
            if keep {
                // Written before the run, so that after an abort it holds the culprit.
                std::fs::create_dir_all(&failures_dir).ok();
                std::fs::write(failures_dir.join("current"), &data).ok();
            }
            if let Err(message) = run(index, mutant, &data) {
                std::fs::create_dir_all(&failures_dir).ok();
                let file = failures_dir.join(format!("{name}-{mutant}"));
                std::fs::write(&file, &data).ok();
                failures
                    .push(format!("{name}: mutant {mutant} panicked ({message}); input kept in {}", file.display()));
            }
        }
    }
    let peaks: Vec<String> = TARGETS
        .iter()
        .enumerate()
        .map(|(i, (name, _))| format!("{name} {} KiB", PEAK[i].load(Ordering::Relaxed) / 1024))
        .collect();
    eprintln!(
        "fuzz: {ran} mutants over {} targets in {:.1} s; largest allocation per target: {}",
        TARGETS.len(),
        started.elapsed().as_secs_f64(),
        peaks.join(", ")
    );
    assert!(failures.is_empty(), "{} failures:\n{}", failures.len(), failures.join("\n"));
}

/// The inputs that once broke a reader (issue 17's aborts and overflows), one folder per target.
#[test]
fn regressions_stay_fixed() {
    let _turn = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/regressions");
    let mut count = 0;
    let mut failures = Vec::new();
    for (index, (name, _)) in TARGETS.iter().enumerate() {
        let Ok(entries) = std::fs::read_dir(dir.join(name)) else { continue };
        let mut files: Vec<PathBuf> = entries.filter_map(|e| e.ok().map(|e| e.path())).collect();
        files.sort();
        for file in files {
            let data = std::fs::read(&file).unwrap();
            count += 1;
            if let Err(message) = run(index, count, &data) {
                failures.push(format!("{}: panicked: {message}", file.display()));
            }
        }
    }
    assert!(count >= 8, "the regression inputs are missing ({count} found in {})", dir.display());
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
