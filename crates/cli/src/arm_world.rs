//! The 3-D arm world behind `ferrobot arm run|bench|check|world`.

use std::path::Path;
use std::time::Instant;

use anyhow::{Context, bail};
use ferrobot_core::nalgebra::{Point3, Vector3};
use ferrobot_sim3d::control::Arm;
use ferrobot_sim3d::{ArmWorld, bench, checks, load_world_spec, skills};
use ferrobot_task::{Location, ObjectQuery, Selector, Step};
use serde::Serialize;

use crate::output::{MachineInfo, emit};

/// The arm world in `world` (the bundled bookshelf when `None`), seeded.
pub(crate) fn load(world: Option<&Path>, seed: u64) -> anyhow::Result<ArmWorld> {
    match world {
        None => Ok(ArmWorld::bookshelf(seed)?),
        Some(path) => {
            let spec = load_world_spec(path)?;
            Ok(ArmWorld::new(spec, seed, path.parent())?)
        }
    }
}

/// The object a query names, or a sentence saying why there is not exactly one.
fn resolve(world: &ArmWorld, titles: &[Option<String>], query: &ObjectQuery) -> anyhow::Result<usize> {
    let matches: Vec<usize> = (0..world.objects().len())
        .filter(|&i| {
            let o = &world.objects()[i].spec;
            let name_ok = query.name.as_ref().is_none_or(|n| o.name.eq_ignore_ascii_case(&n.replace('_', " ")));
            let kind_ok =
                query.kind.as_deref().is_none_or(|k| matches!(k, "object" | "thing" | "item") || k == o.kind.word());
            let colour_ok = query.colour.as_ref().is_none_or(|c| o.colour.eq_ignore_ascii_case(c));
            name_ok && kind_ok && colour_ok
        })
        .collect();
    let matches = match query.about.as_deref() {
        Some(about) => about_filter(titles, query, about, matches)?,
        None => matches,
    };
    let said = [query.colour.as_deref(), Some(query.kind.as_deref().unwrap_or("object"))]
        .into_iter()
        .flatten()
        .collect::<Vec<_>>()
        .join(" ");
    match (matches.len(), query.selector) {
        (0, _) => {
            let have: Vec<&str> = world.objects().iter().map(|o| o.spec.name.as_str()).collect();
            bail!("there is no {said} here (the arm world has: {})", have.join(", "))
        }
        (1, _) => Ok(matches[0]),
        (_, Selector::The) => {
            let names: Vec<&str> = matches.iter().map(|&i| world.objects()[i].spec.name.as_str()).collect();
            bail!("which {said}? There are {}: {}", names.len(), names.join(", "))
        }
        // Any other selector: the nearest to the arm's base.
        _ => Ok(*matches
            .iter()
            .min_by(|&&a, &&b| {
                let d = |i: usize| world.object_pose(i).translation.vector.xy().norm();
                d(a).total_cmp(&d(b))
            })
            .unwrap_or(&matches[0])),
    }
}

#[derive(Serialize)]
struct StepOutcome {
    step: String,
    ok: bool,
    detail: String,
    sim_time_s: f64,
}

#[derive(Serialize)]
struct RunOutput {
    command: String,
    task: serde_json::Value,
    done: bool,
    steps: Vec<StepOutcome>,
    sim_time_s: f64,
    safety_violations: u64,
    safety_stops: Vec<String>,
    trajectory_hash: String,
    /// With `--read-spines`: what the wrist camera read on each book.
    #[serde(skip_serializing_if = "Option::is_none")]
    spines: Option<Vec<SpineReading>>,
}

/// What the wrist camera read on one book's spine.
#[derive(Serialize)]
struct SpineReading {
    object: String,
    /// The title the world gave it (what the spine is printed with).
    label: Option<String>,
    /// Tesseract's line.
    read: Option<String>,
    /// The catalogue title it snapped to: what the resolver then uses.
    title: Option<String>,
}

/// The books' titles as the wrist camera reads them: the camera held in front of each book's
/// spine (placed there, not driven there by the arm; from up to three viewpoints until one
/// reads), the spine cut from the picture, read by Tesseract 5 and snapped to the catalogue's
/// titles. A book whose spine
/// cannot be seen or read has no title.
fn read_titles(world: &ArmWorld, seed: u64) -> anyhow::Result<(Vec<Option<String>>, Vec<SpineReading>)> {
    use ferrobot_books::ocr::{SpineReader, Tesseract, prepare};
    let tesseract = Tesseract::locate()?;
    let catalogue = ferrobot_books::Catalogue::bundled()?;
    let reader = SpineReader::new(&catalogue);
    // Rendered at twice 640 × 480 and averaged, as `bench spines` does.
    let mut cameras = ferrobot_sim3d::camera::Cameras::new(world, 1280, 960)?;
    let intrinsics = ferrobot_render::Intrinsics::from_hfov(1280, 960, 70.0).map_err(|e| anyhow::anyhow!("{e}"))?;
    let mut rng = ferrobot_core::seeded_rng(seed);
    // Viewpoints, tried in turn until one reads: square to the spine 30 cm away, then 22 cm
    // away turned 25° to either side about the print's line (something may stand in front).
    let views = [(0.30, 0.0f64), (0.22, 25.0), (0.22, -25.0)];
    let mut crops = Vec::new();
    // Per book: its object index and, per viewpoint, the index of its crop.
    let mut books: Vec<(usize, Vec<usize>)> = Vec::new();
    for (i, o) in world.objects().iter().enumerate() {
        if o.spec.kind != ferrobot_sim3d::spec::ObjectKind::Book {
            continue;
        }
        let pose = world.object_pose(i);
        let he = o.half_extents;
        // The camera faces the spine with the print's start at the image's top and its
        // letters' tops to the right, as `cut_spine` expects. Standing, the spine is the −y
        // face and the print starts at the top (+z); lying on the table, it is the −x face and
        // the print starts at the +y end.
        let (centre, normal, up) = if he[2] > he[0] {
            (Point3::new(0.0, -he[1], 0.0), -Vector3::y(), Vector3::z())
        } else {
            (Point3::new(-he[0], 0.0, 0.0), -Vector3::x(), Vector3::y())
        };
        let (centre, normal, up) = (pose * centre, pose.rotation * normal, pose.rotation * up);
        let mut seen = Vec::new();
        for (distance, turn_deg) in views {
            let turn = ferrobot_core::nalgebra::UnitQuaternion::from_axis_angle(
                &ferrobot_core::nalgebra::Unit::new_normalize(up),
                f64::to_radians(turn_deg),
            );
            let eye = centre + distance * (turn * normal);
            let camera = ferrobot_render::Camera::look_at(intrinsics, 0.02, 4.0, eye, centre, up)
                .map_err(|e| anyhow::anyhow!("{e}"))?;
            let frame = cameras.render_from(world, &camera)?;
            if let Some(crop) = ferrobot_books::spine::cut_spine(&frame, i as u32 + 1, 2.0, &mut rng) {
                seen.push(crops.len());
                crops.push(prepare(&crop)?);
            }
        }
        books.push((i, seen));
    }
    let dir = std::env::temp_dir().join(format!("ferrobot-arm-spines-{}", std::process::id()));
    let lines = tesseract.read_lines(&crops, &dir);
    let _ = std::fs::remove_dir_all(&dir);
    let lines = lines?;
    let mut titles = vec![None; world.objects().len()];
    let mut readings = Vec::new();
    for (i, seen) in books {
        let resolved = seen
            .iter()
            .find_map(|&k| reader.resolve_title(&catalogue, &lines[k]).map(|(title, _)| (lines[k].clone(), title)));
        let (read, title) = match resolved {
            Some((read, title)) => (Some(read), Some(title)),
            None => (seen.first().map(|&k| lines[k].clone()), None),
        };
        titles[i] = title.clone();
        let o = &world.objects()[i];
        readings.push(SpineReading { object: o.spec.name.clone(), label: o.spec.title.clone(), read, title });
    }
    Ok((titles, readings))
}

/// "the book about swarms": the books among `matches` whose title answers `about` through the
/// library's search (the task layer's rule): all that answer for "all", else the best, a
/// question when two answer equally well, and the titles here when none does.
fn about_filter(
    titles: &[Option<String>],
    query: &ObjectQuery,
    about: &str,
    matches: Vec<usize>,
) -> anyhow::Result<Vec<usize>> {
    let titled: Vec<usize> = matches.into_iter().filter(|&i| titles.get(i).is_some_and(Option::is_some)).collect();
    let titles: Vec<&str> = titled.iter().filter_map(|&i| titles[i].as_deref()).collect();
    let answer = ferrobot_task::titles_about(about, &titles);
    if answer.ranked.is_empty() {
        if titles.is_empty() {
            bail!("I can't see a book about {about}: I can't read a title on any book here");
        }
        let here = titles.iter().map(|t| format!("'{t}'")).collect::<Vec<_>>().join(", ");
        let best = answer
            .catalogue_best
            .map(|b| format!(" (the catalogue's best match is '{b}', which is not here)"))
            .unwrap_or_default();
        bail!("I can't see a book about {about}: the books here are {here}{best}");
    }
    if query.selector == Selector::All {
        return Ok(answer.ranked.iter().map(|&k| titled[k]).collect());
    }
    if answer.tied > 1 && query.selector == Selector::The {
        let listed = answer.ranked[..answer.tied].iter().map(|&k| format!("'{}'", titles[k])).collect::<Vec<_>>();
        bail!("more than one book here is about {about}: {}. Which one?", listed.join(" or "));
    }
    Ok(vec![titled[answer.ranked[0]]])
}

/// Where a place step puts things: (x, y, surface) resolved against the world.
fn place(arm: &mut Arm, target: &Location, held: usize) -> anyhow::Result<String> {
    match target {
        Location::Place { name } => {
            let name = name.replace('_', " ");
            if name.contains("shelf") || name.contains("bookcase") || name.contains("bookshelf") {
                if name.contains("bottom") || name.contains("middle") || name.contains("lower") {
                    bail!(
                        "the gripper reaches boards from above, and only the top board is open above: try \"the top shelf\""
                    );
                }
                let x = skills::free_spot_on_top_board(arm.world, held)
                    .context("there is no free spot on the top board within reach")?;
                skills::place_on_shelf(arm, arm.world.spec().shelf.levels_m.len() - 1, x)?;
                Ok(format!("on the top shelf at x = {x:.2} m"))
            } else if name.contains("table") {
                let (x, y) = skills::free_spot_on_table(arm.world, held)
                    .context("there is no free spot on the table within reach")?;
                skills::place_on_table(arm, x, y)?;
                Ok(format!("on the table at ({x:.2}, {y:.2}) m"))
            } else {
                bail!("the arm world has a table and a shelf, no `{name}`")
            }
        }
        Location::Point { x, y } => {
            let table = arm.world.spec().table.clone();
            let on_table = (x - table.center_xy[0]).abs() <= table.size_m[0] / 2.0
                && (y - table.center_xy[1]).abs() <= table.size_m[1] / 2.0;
            if !on_table {
                bail!("({x}, {y}) is not on the table");
            }
            skills::place_on_table(arm, *x, *y)?;
            Ok(format!("on the table at ({x:.2}, {y:.2}) m"))
        }
        other => bail!("the arm world places on the table or the top shelf, not {}", serde_json::to_string(other)?),
    }
}

fn run_step(arm: &mut Arm, titles: &[Option<String>], step: &Step) -> anyhow::Result<String> {
    match step {
        Step::Pick { object } => {
            let i = resolve(arm.world, titles, object)?;
            if arm.world.held_object() == Some(i) {
                return Ok(format!("already holding the {}", arm.world.objects()[i].spec.name));
            }
            if arm.world.held_object().is_some() {
                bail!("the gripper is already holding something");
            }
            let r = skills::pick(arm, i)?;
            Ok(format!(
                "picked the {} with {:.1} N per pad after {} grasp(s){}",
                r.object,
                r.grip_force_n,
                r.attempts,
                if r.recoveries.is_empty() { String::new() } else { format!(" ({})", r.recoveries.join("; ")) }
            ))
        }
        Step::Place { object, target } => {
            let mut picked = String::new();
            if let Some(q) = object {
                let i = resolve(arm.world, titles, q)?;
                if arm.world.held_object() != Some(i) {
                    picked = format!("{}; ", run_step(arm, titles, &Step::Pick { object: q.clone() })?);
                }
            }
            let Some(held) = arm.world.held_object() else { bail!("the gripper holds nothing to put down") };
            let name = arm.world.objects()[held].spec.name.clone();
            let at = place(arm, target, held)?;
            Ok(format!("{picked}put the {name} {at}"))
        }
        Step::Bring { object, target } => {
            run_step(arm, titles, &Step::Place { object: Some(object.clone()), target: target.clone() })
        }
        Step::Find { object } => {
            let i = resolve(arm.world, titles, object)?;
            let o = &arm.world.objects()[i].spec;
            let p = arm.world.object_pose(i).translation.vector;
            let title = match (&titles[i], &o.title) {
                (Some(t), _) => format!(" ('{t}')"),
                // A printed spine the camera could not read: found by what else was asked.
                (None, Some(_)) => " (its spine could not be read: found by its colour and kind)".to_string(),
                (None, None) => String::new(),
            };
            Ok(format!("found the {}{title} at ({:.2}, {:.2}, {:.2}) m", o.name, p.x, p.y, p.z))
        }
        other => bail!(
            "the arm world runs find, pick and place steps; `{}` needs a mobile robot",
            serde_json::to_value(other)?.get("action").and_then(|a| a.as_str()).unwrap_or("this step")
        ),
    }
}

/// `ferrobot arm run "…"`.
pub fn run_command(
    command: &str,
    world: Option<&Path>,
    seed: u64,
    read_spines: bool,
    json: bool,
) -> anyhow::Result<()> {
    let spec = ferrobot_task::parse_command(command, &ferrobot_task::Context::default())
        .map_err(|c| anyhow::anyhow!("{}", c.error))?;
    let mut world = load(world, seed)?;
    let (titles, spines) = if read_spines {
        let (titles, spines) = read_titles(&world, seed)?;
        (titles, Some(spines))
    } else {
        (world.objects().iter().map(|o| o.spec.title.clone()).collect(), None)
    };
    let mut arm = Arm::new(&mut world);
    let mut steps = Vec::new();
    let mut done = true;
    for step in &spec.steps {
        let name = serde_json::to_value(step)?.get("action").and_then(|a| a.as_str()).unwrap_or("step").to_string();
        match run_step(&mut arm, &titles, step) {
            Ok(detail) => steps.push(StepOutcome { step: name, ok: true, detail, sim_time_s: arm.world.time_s() }),
            Err(e) => {
                steps.push(StepOutcome {
                    step: name,
                    ok: false,
                    detail: format!("{e:#}"),
                    sim_time_s: arm.world.time_s(),
                });
                done = false;
                break;
            }
        }
    }
    let out = RunOutput {
        command: command.to_string(),
        task: serde_json::to_value(&spec)?,
        done,
        sim_time_s: arm.world.time_s(),
        safety_violations: arm.audit.total(),
        safety_stops: arm
            .monitor
            .violations
            .iter()
            .map(|v| format!("{} at {:.3} s: {}", v.rule, v.time_s, v.detail))
            .collect(),
        trajectory_hash: arm.world.trajectory_hash(),
        steps,
        spines,
    };
    if json {
        emit(true, &out)?;
    } else {
        for s in &out.steps {
            outln!("{:>7.2} s  {:5}  {}: {}", s.sim_time_s, if s.ok { "ok" } else { "FAIL" }, s.step, s.detail);
        }
        outln!(
            "{} in {:.2} simulated s; {} safety violations",
            if out.done { "done" } else { "not done" },
            out.sim_time_s,
            out.safety_violations
        );
    }
    if !out.done {
        std::process::exit(1);
    }
    Ok(())
}

#[derive(Serialize)]
struct BenchOutput {
    benchmark: &'static str,
    machine: MachineInfo,
    wall_s: f64,
    #[serde(flatten)]
    report: bench::ArmBenchReport,
    aims: serde_json::Value,
}

/// `ferrobot arm bench` (= `ferrobot bench arm-tasks`).
pub fn bench(quick: bool, seed: u64, json: bool) -> anyhow::Result<()> {
    let mut settings = bench::ArmBenchSettings { seed, ..Default::default() };
    if quick {
        settings.grasp_attempts = 4;
        settings.planning_targets = 20;
        settings.pick_place_runs = 3;
        settings.fault_runs = 2;
        settings.physics_seconds = 2.0;
    }
    let start = Instant::now();
    let report = bench::run_arm_bench(&settings, |stage| eprintln!("arm bench: {stage}"))?;
    let out = BenchOutput {
        benchmark: "arm-tasks",
        machine: MachineInfo::read(),
        wall_s: start.elapsed().as_secs_f64(),
        aims: serde_json::json!({
            "grasp_rate": ">= 0.97 (seed: > 0.85)",
            "planning_rate": ">= 0.99 (seed: > 0.95)",
            "pick_place_mean_sim_s": "<= 20 (seed: < 60)",
            "safety_violations": 0,
            "physics_real_time_factor": ">= 20 with 40 books on one core",
            "render_median_ms": "<= 5 per 320x240 RGB-D frame",
        }),
        report,
    };
    if json {
        return emit(true, &out);
    }
    for g in &out.report.grasp {
        outln!(
            "grasp {:12} {}/{} ({:.0} %), {:.2} grasps per success",
            g.category,
            g.successes,
            g.attempts,
            100.0 * g.rate,
            g.mean_tries
        );
    }
    let p = &out.report.planning;
    outln!(
        "planning      {}/{} ({:.0} %), median {:.1} ms",
        p.successes,
        p.targets,
        100.0 * p.rate,
        p.median_planning_ms
    );
    let pp = &out.report.pick_place;
    outln!(
        "pick & place  {}/{}, mean {:.1} simulated s (max {:.1})",
        pp.successes,
        pp.runs,
        pp.mean_sim_s,
        pp.max_sim_s
    );
    for f in &out.report.faults {
        outln!("fault         {}: held {}/{} ({} after a regrasp)", f.fault, f.held, f.runs, f.recovered);
    }
    outln!(
        "safety        {} violating steps of {} audited, {} stops",
        out.report.safety_violations,
        out.report.audited_steps,
        out.report.safety_stops
    );
    outln!(
        "physics       {:.1}× real time with {} objects",
        out.report.physics_real_time_factor,
        out.report.physics_bodies
    );
    Ok(())
}

#[derive(Serialize)]
struct CheckOutput {
    checks: Vec<checks::Check>,
    all_pass: bool,
}

/// `ferrobot arm check`.
pub fn check(seed: u64, json: bool) -> anyhow::Result<()> {
    let mut list =
        vec![checks::resting_contact(seed)?, checks::slip_angle(0.3), checks::slip_angle(0.6), checks::pendulum(0.5)];
    list.extend(checks::grip_limit(0.8, 0.5, seed)?);
    let all_pass = list.iter().all(|c| c.pass);
    let out = CheckOutput { checks: list, all_pass };
    if json {
        emit(true, &out)?;
    } else {
        for c in &out.checks {
            outln!(
                "{:5} {}: measured {:.4}, closed form {:.4}, error {:.3} {} (≤ {})",
                if c.pass { "ok" } else { "FAIL" },
                c.name,
                c.measured,
                c.expected,
                c.error,
                c.unit,
                c.tolerance
            );
        }
    }
    if !all_pass {
        std::process::exit(1);
    }
    Ok(())
}

#[derive(Serialize)]
struct WorldOutput {
    images: Vec<String>,
    world: String,
    seed: u64,
    steps: u64,
    sim_time_s: f64,
    objects: usize,
    trajectory_hash: String,
    real_time_factor: f64,
}

/// `ferrobot arm world`.
pub fn world(path: Option<&Path>, seed: u64, seconds: f64, png: Option<&Path>, json: bool) -> anyhow::Result<()> {
    anyhow::ensure!(
        seconds.is_finite() && seconds > 0.0 && seconds <= 3600.0,
        "--seconds: must be in (0, 3600], got {seconds}"
    );
    let mut w = load(path, seed)?;
    let steps = (seconds / w.dt_s()).round() as u64;
    let start = Instant::now();
    w.run(steps);
    let wall = start.elapsed().as_secs_f64();
    let mut images = Vec::new();
    if let Some(dir) = png {
        use ferrobot_sim3d::camera::{CameraName, Cameras};
        std::fs::create_dir_all(dir).with_context(|| format!("{}: cannot create the folder", dir.display()))?;
        let mut cameras = Cameras::new(&w, 320, 240)?;
        for (name, camera) in [("overhead", CameraName::Overhead), ("wrist", CameraName::Wrist)] {
            let frame = cameras.render(&w, camera)?;
            for (kind, bytes) in [("rgb", frame.rgb_png()), ("depth", frame.depth_png_mm16())] {
                let bytes = bytes.map_err(|e| anyhow::anyhow!("{e}"))?;
                let file = dir.join(format!("{name}_{kind}.png"));
                std::fs::write(&file, bytes).with_context(|| format!("{}: cannot write", file.display()))?;
                images.push(file.display().to_string());
            }
        }
    }
    emit(
        json,
        &WorldOutput {
            images,
            world: w.spec().name.clone(),
            seed,
            steps,
            sim_time_s: w.time_s(),
            objects: w.objects().len(),
            trajectory_hash: w.trajectory_hash(),
            real_time_factor: w.time_s() / wall.max(1e-9),
        },
    )
}

#[derive(Serialize)]
struct LibraryReading {
    library: u64,
    spines: Vec<SpineReading>,
}

#[derive(Serialize)]
struct SpinesOutput {
    benchmark: &'static str,
    machine: MachineInfo,
    libraries: usize,
    seed: u64,
    books: usize,
    /// Spines whose title snapped to the catalogue title the book carries.
    right: usize,
    /// Spines read as another title.
    wrong: usize,
    /// Spines that did not read (hidden, too small, or too far from every title).
    unread: usize,
    wall_s: f64,
    worlds: Vec<LibraryReading>,
}

/// The bookshelf with its books' titles drawn from the catalogue: `library` seeds which
/// distinct catalogue books (their main titles) the world's books carry.
pub(crate) fn library_world(library: u64, seed: u64) -> anyhow::Result<ArmWorld> {
    use rand::Rng as _;
    let mut spec = ferrobot_sim3d::spec::bookshelf();
    let catalogue = ferrobot_books::Catalogue::bundled()?;
    let mut rng = ferrobot_core::seeded_rng(library);
    let mut order: Vec<usize> = (0..catalogue.len()).collect();
    let books = spec.objects.iter_mut().filter(|o| o.kind == ferrobot_sim3d::spec::ObjectKind::Book);
    for (k, object) in books.enumerate() {
        let j = rng.random_range(k..order.len());
        order.swap(k, j);
        object.title = Some(catalogue.books()[order[k]].main_title().to_string());
    }
    Ok(ArmWorld::new(spec, seed, None)?)
}

/// `ferrobot arm spines`: the bookshelf's spines read by the wrist camera in `libraries` worlds
/// whose books carry random catalogue titles.
pub fn spines(libraries: usize, seed: u64, json: bool) -> anyhow::Result<()> {
    anyhow::ensure!((1..=100).contains(&libraries), "--libraries: must be 1–100, got {libraries}");
    let start = Instant::now();
    let (mut right, mut wrong, mut unread, mut books) = (0, 0, 0, 0);
    let mut worlds = Vec::new();
    for library in seed..seed + libraries as u64 {
        let world = library_world(library, 7)?;
        let (_, spines) = read_titles(&world, library)?;
        for s in &spines {
            books += 1;
            match (&s.title, &s.label) {
                (None, _) => unread += 1,
                (Some(t), Some(l)) if t == l => right += 1,
                _ => wrong += 1,
            }
        }
        worlds.push(LibraryReading { library, spines });
    }
    let out = SpinesOutput {
        benchmark: "arm-spines",
        machine: MachineInfo::read(),
        libraries,
        seed,
        books,
        right,
        wrong,
        unread,
        wall_s: start.elapsed().as_secs_f64(),
        worlds,
    };
    if json {
        return emit(true, &out);
    }
    for w in &out.worlds {
        for s in &w.spines {
            outln!(
                "library {}  {:14} {:50} read {:?} -> {:?}",
                w.library,
                s.object,
                s.label.as_deref().unwrap_or("-"),
                s.read.as_deref().unwrap_or("-"),
                s.title.as_deref().unwrap_or("-")
            );
        }
    }
    outln!("{} of {} spines read right, {} wrong, {} unread", out.right, out.books, out.wrong, out.unread);
    Ok(())
}
