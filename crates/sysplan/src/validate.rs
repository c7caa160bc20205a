//! Validation: every field checked against the [catalogue](crate::catalogue), every problem
//! named by its path (`perception.detectors[0]`) and, for YAML text, its line.

use serde::Serialize;

use crate::catalogue::{Catalogue, Choice, catalogue};
use crate::error::SysplanError;
use crate::spec::SystemSpec;

/// One thing wrong with a spec.
#[derive(Clone, Debug, PartialEq, Eq, Serialize)]
pub struct Problem {
    /// The field's path (`perception.detectors[0]`).
    pub field: String,
    /// Its 1-based line in the spec's text (0: not known, e.g. a spec built in memory).
    pub line: usize,
    /// What is wrong and what would be right.
    pub message: String,
}

impl std::fmt::Display for Problem {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        if self.line > 0 {
            write!(f, "line {}: {}: {}", self.line, self.field, self.message)
        } else {
            write!(f, "{}: {}", self.field, self.message)
        }
    }
}

/// The text format of a spec.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Format {
    /// YAML (also what `.yml` files are read as).
    Yaml,
    /// JSON.
    Json,
}

impl Format {
    /// The format a file name says (`.json` is JSON, anything else YAML).
    pub fn of_path(path: &std::path::Path) -> Format {
        match path.extension().and_then(|e| e.to_str()) {
            Some(e) if e.eq_ignore_ascii_case("json") => Format::Json,
            _ => Format::Yaml,
        }
    }
}

/// Reads and validates a spec: a parse error names its line and column, each problem its field
/// and (for YAML) its line. `origin` names the text in errors (a file name).
pub fn read_spec(text: &str, format: Format, origin: &str) -> Result<SystemSpec, SysplanError> {
    let spec = parse_spec(text, format, origin)?;
    let mut problems = validate(&spec);
    if problems.is_empty() {
        return Ok(spec);
    }
    if format == Format::Yaml {
        locate_problems(text, &mut problems);
    }
    Err(SysplanError::Invalid { origin: origin.to_string(), problems })
}

/// Fills in the line of each problem from the YAML text its spec was read from.
pub fn locate_problems(text: &str, problems: &mut [Problem]) {
    for p in problems {
        p.line = ferrobot_core::yaml::locate(text, &p.field).0;
    }
}

/// Parses a spec without validating it (shapes and types only: an unknown field is an error).
pub fn parse_spec(text: &str, format: Format, origin: &str) -> Result<SystemSpec, SysplanError> {
    match format {
        Format::Yaml => serde_norway::from_str(text).map_err(|e| {
            let located = ferrobot_core::yaml::split_error(&e, "spec");
            SysplanError::Parse {
                origin: origin.to_string(),
                line: located.line,
                column: located.column,
                field: located.field,
                message: located.message,
            }
        }),
        Format::Json => serde_json::from_str(text).map_err(|e| {
            let mut message = e.to_string();
            if let Some(cut) = message.rfind(" at line ") {
                message.truncate(cut);
            }
            SysplanError::Parse {
                origin: origin.to_string(),
                line: e.line(),
                column: e.column(),
                field: "spec".into(),
                message,
            }
        }),
    }
}

/// Every problem of a spec, in field order; empty when it is valid.
pub fn validate(spec: &SystemSpec) -> Vec<Problem> {
    let cat = catalogue();
    let mut out = Checks { problems: Vec::new() };
    out.check(spec, &cat);
    out.problems
}

struct Checks {
    problems: Vec<Problem>,
}

/// "a, b or c".
fn list(ids: &[&str]) -> String {
    match ids {
        [] => "(none)".into(),
        [one] => format!("`{one}`"),
        [rest @ .., last] => {
            format!("{} or `{last}`", rest.iter().map(|i| format!("`{i}`")).collect::<Vec<_>>().join(", "))
        }
    }
}

impl Checks {
    fn push(&mut self, field: impl Into<String>, message: impl Into<String>) {
        self.problems.push(Problem { field: field.into(), line: 0, message: message.into() });
    }

    /// Checks a choice by id: known, for this robot kind, started by `spec run`. Returns the
    /// choice when it is all three.
    fn choose<'c>(
        &mut self,
        field: &str,
        what: &str,
        value: &str,
        choices: &'c [Choice],
        kind: &str,
    ) -> Option<&'c Choice> {
        let fitting: Vec<&str> = choices.iter().filter(|c| c.applies_to(kind) && c.in_spec_run).map(|c| c.id).collect();
        match choices.iter().find(|c| c.id == value) {
            None => {
                let ids: Vec<&str> = choices.iter().map(|c| c.id).collect();
                let mut message = format!("`{value}` is not available; choose one of {}", list(&fitting));
                if let Some(close) = ferrobot_core::suggest::closest(value, ids.iter().copied(), 3) {
                    message.push_str(&format!(" (did you mean `{close}`?)"));
                }
                let _ = what;
                self.push(field, message);
                None
            }
            Some(c) if !c.applies_to(kind) => {
                self.push(
                    field,
                    format!(
                        "`{value}` is for {} robots, not `{kind}`; choose one of {}",
                        c.kinds.join("/"),
                        list(&fitting)
                    ),
                );
                None
            }
            Some(c) if !c.in_spec_run => {
                self.push(
                    field,
                    format!(
                        "`{value}` is in this build ({}), but `ferrobot spec run` does not start it; choose one of {}",
                        c.implemented_by,
                        list(&fitting)
                    ),
                );
                None
            }
            Some(c) => Some(c),
        }
    }

    fn check(&mut self, spec: &SystemSpec, cat: &Catalogue) {
        if spec.name.trim().is_empty() {
            self.push("name", "is empty; give the system a name");
        }
        let kind = spec.robot.kind.as_str();
        let known_kind = self.choose("robot.kind", "robot kind", kind, &cat.robot_kinds, kind).is_some();
        if !known_kind {
            // Everything below depends on the kind.
            return;
        }
        self.robot(spec, cat);
        self.perception(spec, cat);
        self.decision(spec, cat);
        self.planning(spec, cat);
        self.learning(spec, cat);
        self.swarm(spec, cat);
        self.safety(spec, cat);
        let target = spec.deployment.target.as_str();
        if self.choose("deployment.target", "deployment", target, &cat.deployments, kind).is_some()
            && kind == "fleet"
            && target != "fleet"
        {
            self.push("deployment.target", "a fleet runs as `fleet` (one process per robot)");
        }
    }

    fn robot(&mut self, spec: &SystemSpec, cat: &Catalogue) {
        let r = &spec.robot;
        let kind = r.kind.as_str();
        let (min, max) = match kind {
            "swarm" => (2, 50),
            "fleet" => (1, 50),
            _ => (1, 1),
        };
        if !(min..=max).contains(&r.count) {
            let message = if min == max {
                format!("a `{kind}` system has one robot, got {}", r.count)
            } else {
                format!("a `{kind}` needs {min}–{max} robots, got {}", r.count)
            };
            self.push("robot.count", message);
        }
        if let Some(world) = &r.world {
            let file = world.ends_with(".yaml") || world.ends_with(".yml");
            if !(file && kind != "swarm") {
                self.choose("robot.world", "world", world, &cat.worlds, kind);
            }
        }
        for (i, s) in r.sensors.iter().enumerate() {
            let field = format!("robot.sensors[{i}]");
            let choices: Vec<Choice> = cat.sensors.iter().map(|s| s.choice.clone()).collect();
            let Some(found) = self.choose(&format!("{field}.kind"), "sensor", &s.kind, &choices, kind) else {
                continue;
            };
            let rate = cat.sensors.iter().find(|c| c.choice.id == found.id).and_then(|c| c.rate_hz);
            match (s.rate_hz, rate) {
                (Some(asked), Some(has)) if (asked - has).abs() > 1e-9 => self.push(
                    format!("{field}.rate_hz"),
                    format!("the {} runs at {has} Hz in this build; {asked} Hz is not available", found.label),
                ),
                (Some(asked), None) => self.push(
                    format!("{field}.rate_hz"),
                    format!("the {} renders on demand (no fixed rate); leave `rate_hz` out (got {asked})", found.label),
                ),
                _ => {}
            }
            if r.sensors[..i].iter().any(|o| o.kind == s.kind) {
                self.push(format!("{field}.kind"), format!("`{}` is listed twice", s.kind));
            }
        }
    }

    fn perception(&mut self, spec: &SystemSpec, cat: &Catalogue) {
        let kind = spec.robot.kind.as_str();
        let p = &spec.perception;
        if kind == "swarm" && (!p.detectors.is_empty() || p.camera.is_some()) {
            self.push(
                "perception",
                "a swarm's robots share their positions over the message bus; they have no detectors in this build (leave `perception` out)",
            );
            return;
        }
        let mut colour_shape = false;
        for (i, d) in p.detectors.iter().enumerate() {
            let field = format!("perception.detectors[{i}]");
            if i > 0 {
                self.push(field, "the task layer sees through one detector at a time; list one");
                continue;
            }
            if self.choose(&field, "detector", d, &cat.detectors, kind).is_some() {
                colour_shape = d == "colour-shape";
            }
        }
        if let Some(camera) = &p.camera
            && self.choose("perception.camera", "camera", camera, &cat.cameras, kind).is_some()
            && !colour_shape
        {
            self.push("perception.camera", "a camera goes with the `colour-shape` detector (ground truth needs none)");
        }
    }

    fn decision(&mut self, spec: &SystemSpec, cat: &Catalogue) {
        let kind = spec.robot.kind.as_str();
        let d = &spec.decision;
        let Some(framework) =
            self.choose("decision.framework", "framework", &d.framework, &cat.decision_frameworks, kind)
        else {
            return;
        };
        let framework = framework.id;
        if framework == "tasks" && d.tasks.is_empty() {
            self.push("decision.tasks", "is empty; give at least one plain-language task (e.g. \"go to the kitchen\")");
        }
        if !d.tasks.is_empty() && !matches!(kind, "mobile" | "arm" | "fleet") {
            self.push("decision.tasks", format!("a `{kind}` runs no plain-language tasks"));
        }
        for (i, t) in d.tasks.iter().enumerate() {
            let chars = t.trim().chars().count();
            if chars == 0 {
                self.push(format!("decision.tasks[{i}]"), "is empty");
            } else if chars > 1000 {
                self.push(format!("decision.tasks[{i}]"), format!("is {chars} characters long; the limit is 1000"));
            }
        }
        match (&d.behavior_tree, framework) {
            (None, "behavior-tree") => self.push("decision.behavior_tree", "is missing: give `file` or `xml`"),
            (Some(bt), _) => {
                if bt.file.is_some() == bt.xml.is_some() {
                    self.push("decision.behavior_tree", "give exactly one of `file` and `xml`");
                }
                if let Some(mock) = &bt.mock
                    && !mock.is_object()
                {
                    self.push(
                        "decision.behavior_tree.mock",
                        "must be a mock specification object (ferrobot-bt's format)",
                    );
                }
            }
            (None, _) => {}
        }
        match (&d.fsm, framework) {
            (None, "fsm") => self.push("decision.fsm", "is missing: give `initial`, `transitions` and `events`"),
            (Some(fsm), _) => {
                let states: Vec<&str> = fsm.transitions.iter().flat_map(|t| [t.from.as_str(), t.to.as_str()]).collect();
                if fsm.transitions.is_empty() {
                    self.push("decision.fsm.transitions", "is empty");
                }
                if !states.contains(&fsm.initial.as_str()) {
                    self.push(
                        "decision.fsm.initial",
                        format!("`{}` is in no transition (states: {})", fsm.initial, dedup(&states).join(", ")),
                    );
                }
                if let Some(end) = &fsm.expect_final
                    && !states.contains(&end.as_str())
                {
                    self.push("decision.fsm.expect_final", format!("`{end}` is in no transition"));
                }
                for (i, t) in fsm.transitions.iter().enumerate() {
                    for (name, value) in [("from", &t.from), ("event", &t.event), ("to", &t.to)] {
                        if value.trim().is_empty() {
                            self.push(format!("decision.fsm.transitions[{i}].{name}"), "is empty");
                        }
                    }
                    if fsm.transitions[..i].iter().any(|o| o.from == t.from && o.event == t.event) {
                        self.push(
                            format!("decision.fsm.transitions[{i}]"),
                            format!(
                                "`{}` on `{}` is already defined (a transition table has one per pair)",
                                t.from, t.event
                            ),
                        );
                    }
                }
                if fsm.events.len() > 100_000 {
                    self.push("decision.fsm.events", "more than 100,000 events");
                }
            }
            (None, _) => {}
        }
    }

    fn planning(&mut self, spec: &SystemSpec, cat: &Catalogue) {
        let kind = spec.robot.kind.as_str();
        let p = &spec.planning;
        if let Some(grid) = &p.grid {
            self.choose("planning.grid", "grid planner", grid, &cat.grid_planners, kind);
        }
        if let Some(sampling) = &p.sampling {
            self.choose("planning.sampling", "sampling planner", sampling, &cat.sampling_planners, kind);
        }
        if let Some(mapf) = &p.mapf {
            self.choose("planning.mapf", "MAPF solver", mapf, &cat.mapf_solvers, kind);
        }
    }

    fn learning(&mut self, spec: &SystemSpec, cat: &Catalogue) {
        let Some(l) = &spec.learning else { return };
        let kind = spec.robot.kind.as_str();
        let algorithm =
            self.choose("learning.algorithm", "algorithm", &l.algorithm, &cat.rl_algorithms, kind).is_some();
        let envs: Vec<Choice> = cat.rl_envs.iter().map(|e| e.choice.clone()).collect();
        let env = self.choose("learning.env", "environment", &l.env, &envs, kind).is_some();
        if algorithm
            && env
            && let Some(e) = cat.rl_envs.iter().find(|e| e.choice.id == l.env)
            && !e.algorithms.contains(&l.algorithm.as_str())
        {
            self.push(
                "learning.algorithm",
                format!("`{}` does not train on `{}`; choose one of {}", l.algorithm, l.env, list(e.algorithms)),
            );
        }
        if !(1..=10_000_000).contains(&l.steps) {
            self.push("learning.steps", format!("must be 1–10,000,000 environment steps, got {}", l.steps));
        }
        if !(1..=1000).contains(&l.eval_episodes) {
            self.push("learning.eval_episodes", format!("must be 1–1000, got {}", l.eval_episodes));
        }
    }

    fn swarm(&mut self, spec: &SystemSpec, cat: &Catalogue) {
        let kind = spec.robot.kind.as_str();
        match (&spec.swarm, kind) {
            (None, "swarm") => self.push("swarm", "is missing: a swarm needs `shape` (line, circle, square, triangle)"),
            (Some(_), other) if other != "swarm" => {
                self.push("swarm", format!("goes with robot.kind `swarm`, not `{other}`"))
            }
            (Some(s), _) => {
                self.choose("swarm.shape", "shape", &s.shape, &cat.formation_shapes, kind);
                self.choose("swarm.assignment", "assignment", &s.assignment, &cat.assignments, kind);
                if !(s.time_limit_s.is_finite() && s.time_limit_s > 0.0 && s.time_limit_s <= 3600.0) {
                    self.push("swarm.time_limit_s", format!("must be in (0, 3600] s, got {}", s.time_limit_s));
                }
            }
            (None, _) => {}
        }
    }

    fn safety(&mut self, spec: &SystemSpec, cat: &Catalogue) {
        let kind = spec.robot.kind.as_str();
        let s = &spec.safety;
        let values = [
            ("max_speed_mps", s.max_speed_mps),
            ("max_yaw_rate_radps", s.max_yaw_rate_radps),
            ("max_accel_mps2", s.max_accel_mps2),
            ("min_clearance_m", s.min_clearance_m),
            ("max_grip_force_n", s.max_grip_force_n),
            ("task_time_limit_s", s.task_time_limit_s),
        ];
        for (field, value) in values {
            let Some(value) = value else { continue };
            let Some(range) = cat.safety_limits.iter().find(|l| l.field == field) else { continue };
            let path = format!("safety.{field}");
            if !range.kinds.contains(&kind) {
                self.push(path, format!("applies to {} robots, not `{kind}`", range.kinds.join("/")));
            } else if !(value.is_finite() && value >= range.min && value <= range.max) {
                self.push(path, format!("{value} is outside {}–{} ({})", range.min, range.max, range.label));
            }
        }
    }
}

fn dedup<'a>(items: &[&'a str]) -> Vec<&'a str> {
    let mut out: Vec<&str> = Vec::new();
    for i in items {
        if !out.contains(i) {
            out.push(i);
        }
    }
    out
}
