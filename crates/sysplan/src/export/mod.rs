//! Exports: the spec as a document a person reads (DOCX, XLSX, PDF: one table per section, each
//! choice with what implements it and its measured figure), or as data (YAML, JSON).
//!
//! All three documents are built from the same [`Document`], so they say the same things.

mod docx;
mod pdf;
mod xlsx;

use serde::Serialize;

use crate::catalogue::{Catalogue, Choice, catalogue};
use crate::error::SysplanError;
use crate::launch::launches;
use crate::spec::SystemSpec;

/// An export format.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum ExportFormat {
    /// Word (Office Open XML).
    Docx,
    /// Excel (Office Open XML).
    Xlsx,
    /// PDF with an embedded font.
    Pdf,
    /// The spec as YAML.
    Yaml,
    /// The spec as JSON.
    Json,
}

impl ExportFormat {
    /// Every format, in the order the page lists them.
    pub const ALL: [ExportFormat; 5] =
        [ExportFormat::Docx, ExportFormat::Xlsx, ExportFormat::Pdf, ExportFormat::Yaml, ExportFormat::Json];

    /// The format called `name` (`docx`, `xlsx`, `pdf`, `yaml`/`yml`, `json`).
    pub fn parse(name: &str) -> Result<ExportFormat, SysplanError> {
        Ok(match name.to_ascii_lowercase().as_str() {
            "docx" => ExportFormat::Docx,
            "xlsx" => ExportFormat::Xlsx,
            "pdf" => ExportFormat::Pdf,
            "yaml" | "yml" => ExportFormat::Yaml,
            "json" => ExportFormat::Json,
            _ => return Err(SysplanError::UnknownFormat { name: name.to_string() }),
        })
    }

    /// The file extension.
    pub fn extension(self) -> &'static str {
        match self {
            ExportFormat::Docx => "docx",
            ExportFormat::Xlsx => "xlsx",
            ExportFormat::Pdf => "pdf",
            ExportFormat::Yaml => "yaml",
            ExportFormat::Json => "json",
        }
    }

    /// The media type for HTTP.
    pub fn media_type(self) -> &'static str {
        match self {
            ExportFormat::Docx => "application/vnd.openxmlformats-officedocument.wordprocessingml.document",
            ExportFormat::Xlsx => "application/vnd.openxmlformats-officedocument.spreadsheetml.sheet",
            ExportFormat::Pdf => "application/pdf",
            ExportFormat::Yaml => "application/yaml",
            ExportFormat::Json => "application/json",
        }
    }
}

/// Writes `spec` in `format`. The same spec gives the same bytes (no timestamps are written).
pub fn export(spec: &SystemSpec, format: ExportFormat) -> Result<Vec<u8>, SysplanError> {
    match format {
        ExportFormat::Yaml => serde_norway::to_string(spec)
            .map(String::into_bytes)
            .map_err(|e| SysplanError::Export { format: "yaml", message: e.to_string() }),
        ExportFormat::Json => {
            serde_json::to_vec_pretty(spec).map_err(|e| SysplanError::Export { format: "json", message: e.to_string() })
        }
        ExportFormat::Docx => docx::write(&Document::of(spec)),
        ExportFormat::Xlsx => xlsx::write(&Document::of(spec)),
        ExportFormat::Pdf => pdf::write(&Document::of(spec)),
    }
}

/// One line of a section's table.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Row {
    /// The spec's field (`perception.detectors[0]`).
    pub field: String,
    /// The choice, as a person reads it.
    pub value: String,
    /// What implements it in ferrobot.
    pub implemented_by: String,
    /// The measured figure and where it is written down.
    pub figure: String,
}

/// A section of the document: a heading and its table.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Section {
    /// The heading.
    pub title: String,
    /// The rows.
    pub rows: Vec<Row>,
}

/// What every document export says, built once from a spec.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Document {
    /// The system's name.
    pub title: String,
    /// Its description.
    pub description: String,
    /// Its notes.
    pub notes: Vec<String>,
    /// The sections, robot first.
    pub sections: Vec<Section>,
    /// What `ferrobot spec run` starts for it.
    pub runs: Vec<String>,
}

/// The table's column headings.
pub const COLUMNS: [&str; 4] = ["Field", "Choice", "Implemented by", "Measured figure (source)"];

fn figure_of(c: &Choice) -> String {
    match (c.figure, c.source) {
        (Some(f), Some(s)) => format!("{f} ({s})"),
        (Some(f), None) => f.to_string(),
        _ => String::new(),
    }
}

fn chosen(field: &str, value: &str, choices: &[Choice]) -> Row {
    match choices.iter().find(|c| c.id == value) {
        Some(c) => Row {
            field: field.into(),
            value: format!("{} ({})", c.label, c.id),
            implemented_by: c.implemented_by.into(),
            figure: figure_of(c),
        },
        None => plain(field, value),
    }
}

fn plain(field: &str, value: impl Into<String>) -> Row {
    Row { field: field.into(), value: value.into(), implemented_by: String::new(), figure: String::new() }
}

impl Document {
    /// The document of a spec.
    pub fn of(spec: &SystemSpec) -> Document {
        let cat: Catalogue = catalogue();
        let r = &spec.robot;
        let mut robot =
            vec![chosen("robot.kind", &r.kind, &cat.robot_kinds), plain("robot.count", r.count.to_string())];
        let world = r.world.clone().unwrap_or_else(|| {
            match r.kind.as_str() {
                "arm" => "bookshelf",
                "swarm" => "open-field",
                _ => "home",
            }
            .into()
        });
        robot.push(chosen("robot.world", &world, &cat.worlds));
        robot.push(plain("robot.seed", r.seed.to_string()));
        let sensors: Vec<Choice> = cat.sensors.iter().map(|s| s.choice.clone()).collect();
        for (i, s) in r.sensors.iter().enumerate() {
            let mut row = chosen(&format!("robot.sensors[{i}]"), &s.kind, &sensors);
            let rate = s.rate_hz.or_else(|| cat.sensors.iter().find(|c| c.choice.id == s.kind).and_then(|c| c.rate_hz));
            if let Some(rate) = rate {
                row.value.push_str(&format!(", {rate} Hz"));
            }
            robot.push(row);
        }
        let mut perception = Vec::new();
        for (i, d) in spec.perception.detectors.iter().enumerate() {
            perception.push(chosen(&format!("perception.detectors[{i}]"), d, &cat.detectors));
        }
        if let Some(c) = &spec.perception.camera {
            perception.push(chosen("perception.camera", c, &cat.cameras));
        }
        if perception.is_empty() {
            perception.push(chosen("perception.detectors", "ground-truth", &cat.detectors));
        }
        let d = &spec.decision;
        let mut decision = vec![chosen("decision.framework", &d.framework, &cat.decision_frameworks)];
        for (i, t) in d.tasks.iter().enumerate() {
            decision.push(plain(&format!("decision.tasks[{i}]"), format!("\u{201c}{t}\u{201d}")));
        }
        if let Some(bt) = &d.behavior_tree {
            let what = match (&bt.file, &bt.xml) {
                (Some(f), _) => format!("file {f}"),
                _ => "inline XML".into(),
            };
            decision.push(plain("decision.behavior_tree", what));
        }
        if let Some(fsm) = &d.fsm {
            decision.push(plain(
                "decision.fsm",
                format!(
                    "starts in {}, {} transitions, {} events",
                    fsm.initial,
                    fsm.transitions.len(),
                    fsm.events.len()
                ),
            ));
            for (i, t) in fsm.transitions.iter().enumerate() {
                decision.push(plain(
                    &format!("decision.fsm.transitions[{i}]"),
                    format!("{} —{}→ {}", t.from, t.event, t.to),
                ));
            }
        }
        let p = &spec.planning;
        let mut planning = Vec::new();
        if let Some(g) = &p.grid {
            planning.push(chosen("planning.grid", g, &cat.grid_planners));
        }
        if let Some(s) = &p.sampling {
            planning.push(chosen("planning.sampling", s, &cat.sampling_planners));
        }
        if let Some(m) = &p.mapf {
            planning.push(chosen("planning.mapf", m, &cat.mapf_solvers));
        }
        let mut sections = vec![
            Section { title: "Robot".into(), rows: robot },
            Section { title: "Perception".into(), rows: perception },
            Section { title: "Decision making".into(), rows: decision },
        ];
        if !planning.is_empty() {
            sections.push(Section { title: "Planning".into(), rows: planning });
        }
        if let Some(s) = &spec.swarm {
            sections.push(Section {
                title: "Swarm".into(),
                rows: vec![
                    chosen("swarm.shape", &s.shape, &cat.formation_shapes),
                    chosen("swarm.assignment", &s.assignment, &cat.assignments),
                    plain("swarm.time_limit_s", format!("{} s", s.time_limit_s)),
                ],
            });
        }
        if let Some(l) = &spec.learning {
            let envs: Vec<Choice> = cat.rl_envs.iter().map(|e| e.choice.clone()).collect();
            sections.push(Section {
                title: "Learning".into(),
                rows: vec![
                    chosen("learning.algorithm", &l.algorithm, &cat.rl_algorithms),
                    chosen("learning.env", &l.env, &envs),
                    plain("learning.steps", format!("{} environment steps", l.steps)),
                    plain("learning.eval_episodes", l.eval_episodes.to_string()),
                ],
            });
        }
        let s = &spec.safety;
        let mut safety = Vec::new();
        for (field, value) in [
            ("max_speed_mps", s.max_speed_mps),
            ("max_yaw_rate_radps", s.max_yaw_rate_radps),
            ("max_accel_mps2", s.max_accel_mps2),
            ("min_clearance_m", s.min_clearance_m),
            ("max_grip_force_n", s.max_grip_force_n),
            ("task_time_limit_s", s.task_time_limit_s),
        ] {
            let Some(range) = cat.safety_limits.iter().find(|l| l.field == field) else { continue };
            if !range.kinds.contains(&r.kind.as_str()) {
                continue;
            }
            let (value, origin) = match value {
                Some(v) => (v, "set by the spec"),
                None => (range.default, "the robot's own"),
            };
            safety.push(Row {
                field: format!("safety.{field}"),
                value: format!("{value} ({origin})"),
                implemented_by: range.implemented_by.into(),
                figure: range.label.into(),
            });
        }
        if !safety.is_empty() {
            sections.push(Section { title: "Safety limits".into(), rows: safety });
        }
        sections.push(Section {
            title: "Deployment".into(),
            rows: vec![chosen("deployment.target", &spec.deployment.target, &cat.deployments)],
        });
        let runs = launches(spec).iter().map(describe).collect();
        Document {
            title: spec.name.clone(),
            description: spec.description.clone(),
            notes: spec.notes.clone(),
            sections,
            runs,
        }
    }
}

/// One line saying what a launch starts.
fn describe(launch: &crate::launch::Launch) -> String {
    use crate::launch::Launch;
    match launch {
        Launch::Tasks { robot, tasks, .. } => {
            format!("{} task(s) on the {robot} robot: {}", tasks.len(), tasks.join("; "))
        }
        Launch::FleetTasks { robots, tasks, .. } => {
            format!("{} task(s) on {robots} robot process(es) over ROS 2 / Zenoh: {}", tasks.len(), tasks.join("; "))
        }
        Launch::Training { algorithm, env, steps, .. } => format!("training {algorithm} on {env} for {steps} steps"),
        Launch::Formation { robots, shape, .. } => format!("a {shape} formation of {robots} robots"),
        Launch::BehaviorTree { .. } => "the behavior tree, ticked with scripted leaves".into(),
        Launch::StateMachine(fsm) => format!("the state machine, fed {} events", fsm.events.len()),
    }
}
