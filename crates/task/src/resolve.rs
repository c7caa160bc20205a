//! Grounding: a [`TaskSpec`] + a [`WorldModel`] + a [`Context`] → a [`Plan`] whose every reference
//! names a real object or point, or a [`Clarification`] that says why not (ambiguous, not found,
//! impossible, nothing to refer to).
//!
//! Conventions:
//! - Distances for "nearest"/"farthest"/"a …" are measured from where the robot will be when the
//!   step starts: its pose for the first step, then the end of the previous step's motion.
//! - "left-most" is the largest world y and "right-most" the smallest (REP-103: x forward, y
//!   left, so for a robot facing +x, +y is on its left). The world frame is used rather than the
//!   robot's current heading so the answer does not change as the robot turns.
//! - "near X" keeps the closest object to X, when it is within [`NEAR_MAX_M`] of X, and those
//!   about as close (within half its distance more, at most [`NEAR_SLACK_M`]).
//! - Ambiguous answers describe each candidate by the closest landmark (place or bin) that singles
//!   it out, and suggest phrases the parser reads back ("the red ball near n2").

use ferrobot_core::suggest::closest;

use crate::grounded_plan::{Action, Delivery, Destination, Plan};
use crate::lang::{Context, DEFAULT_WAIT_S, describe, i_can, same_kind};
pub use crate::matching::{NEAR_MAX_M, NEAR_SLACK_M};
use crate::matching::{dist, matches, near_filter, near_or_closest, norm, same_colour, size_filter};
use crate::spec::{Clarification, ClarificationKind, Location, ObjectQuery, Selector, Step, TaskSpec};
use crate::world_model::{ObjectInfo, PlaceKind, WorldModel};

/// "next to X" is a point this far from X's centre, on the side the robot comes from (m).
pub const NEXT_TO_OFFSET_M: f64 = 0.35;

/// Grounds `spec` in `model`. On success `context` remembers the objects and place the command
/// referred to (so a later "put it there" works). On failure only [`Context::pending`] changes:
/// it holds the command when the answer was "which one?", so that a bare reply ("the one near
/// n2") finishes it.
///
/// `Bring`, `Place` and `Sort` become [`Action::Deliver`] items (the executor orders them),
/// except that what the robot already holds is put down with [`Action::PlaceHeld`]. Sorting
/// skips objects already in their bin, objects the gripper cannot take and objects with no bin of
/// their colour; it fails only when nothing is left to do.
pub fn resolve(spec: &TaskSpec, model: &WorldModel, context: &mut Context) -> Result<Plan, Clarification> {
    let mut r = Resolver {
        model,
        here: [model.robot.pose[0], model.robot.pose[1]],
        holding: model.robot.holding.clone(),
        ctx: context.clone(),
        ambiguous: std::cell::RefCell::new(None),
        moved: std::collections::HashMap::new(),
    };
    // A new command answers (or replaces) any earlier "which one?".
    context.pending = None;
    r.ctx.pending = None;
    if spec.steps.is_empty() {
        return Err(clarify(ClarificationKind::Empty, format!("There is nothing to do. {}", i_can()), Vec::new()));
    }
    let mut actions: Vec<Action> = Vec::new();
    let mut previous: Option<&Step> = None;
    for step in &spec.steps {
        let before = r.ctx.objects.clone();
        let holding_before = r.holding.clone();
        let mut new = match r.step(step) {
            Ok(new) => {
                for action in &new {
                    match action {
                        Action::Deliver { items } => {
                            for item in items {
                                r.moved.insert(item.object.clone(), item.to.point);
                            }
                        }
                        Action::PlaceHeld { to } => {
                            if let Some(held) = &holding_before {
                                r.moved.insert(held.clone(), to.point);
                            }
                        }
                        _ => {}
                    }
                }
                new
            }
            Err(c) => {
                // Remember the question so a bare answer ("the one near n2") finishes the command.
                if c.kind == ClarificationKind::Ambiguous
                    && let Some(q) = r.ambiguous.borrow_mut().take()
                {
                    context.pending = Some((spec.clone(), q));
                }
                return Err(c);
            }
        };
        // "put the red ball and the blue ball in their bins", "put them in the red bin": one step
        // per object was written, but it is one delivery (the executor orders it) and "them"
        // means all of them afterwards.
        if previous.is_some_and(|p| same_delivery(p, step))
            && let (Some(Action::Deliver { items }), [Action::Deliver { items: more }]) =
                (actions.last_mut(), new.as_mut_slice())
        {
            items.append(more);
            let mut objects = before;
            objects.append(&mut r.ctx.objects);
            r.ctx.objects = objects;
            new.clear();
        }
        // "fetch the red cube and put it in the red bin": delivering one object twice in a row
        // is one delivery to the second place.
        if let (Some(Action::Deliver { items }), [Action::Deliver { items: next }]) =
            (actions.last_mut(), new.as_slice())
            && let ([first], [second]) = (items.as_mut_slice(), next.as_slice())
            && first.object == second.object
        {
            first.to = second.to.clone();
            new.clear();
        }
        actions.extend(new);
        previous = Some(step);
    }
    *context = r.ctx;
    Ok(Plan { actions })
}

/// Whether two consecutive steps deliver to the same place, so their deliveries are one.
fn same_delivery(a: &Step, b: &Step) -> bool {
    match (a, b) {
        (Step::Place { object: Some(_), target: t1 }, Step::Place { object: Some(_), target: t2 })
        | (Step::Bring { target: t1, .. }, Step::Bring { target: t2, .. }) => t1 == t2,
        _ => false,
    }
}

fn clarify(kind: ClarificationKind, error: impl Into<String>, suggestions: Vec<String>) -> Clarification {
    Clarification { error: error.into(), kind, suggestions }
}

/// "3", "1.5", "-0.25": two decimals at most, no trailing zeros.
fn num(v: f64) -> String {
    let s = format!("{v:.2}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" { "0".into() } else { s.to_string() }
}

pub(crate) fn point_label(p: [f64; 2]) -> String {
    format!("({}, {})", num(p[0]), num(p[1]))
}

/// Clearance kept between the robot's edge and a solid thing at a goal (m): the planning map's
/// lethal margin.
const GOAL_CLEARANCE_M: f64 = 0.02;

/// Checks that the robot's centre can stand at `p`: inside the world, clear of every solid
/// thing by the robot's radius. When it cannot, the answer says why and, where a free point is
/// near, offers it (a [`ClarificationKind::Confirm`] whose suggestion is the command to say).
fn check_point(model: &WorldModel, p: [f64; 2]) -> Result<(), Clarification> {
    let Some([x0, y0, x1, y1]) = model.bounds else { return Ok(()) };
    let r = model.robot.radius_m.max(0.0) + GOAL_CLEARANCE_M;
    let label = point_label(p);
    let span = format!("{}–{}", point_label([x0, y0]), point_label([x1, y1]));
    if !(x0..=x1).contains(&p[0]) || !(y0..=y1).contains(&p[1]) {
        let inside = [p[0].clamp(x0 + r, x1 - r), p[1].clamp(y0 + r, y1 - r)];
        let offer = nearest_free(model, inside, r).unwrap_or(inside);
        return Err(clarify(
            ClarificationKind::Impossible,
            format!("{label} is outside the world, which spans {span}."),
            vec![format!("go to {}", point_label(offer))],
        ));
    }
    let Some((what, inside)) = blocker(model, p, r) else { return Ok(()) };
    let question = match nearest_free(model, p, r) {
        Some(q) if inside => {
            (format!("{label} is inside the {what}; shall I go next to it, to {}?", point_label(q)), q)
        }
        Some(q) => {
            (format!("{label} is too close to the {what} for the robot; shall I go to {} instead?", point_label(q)), q)
        }
        None => {
            return Err(clarify(
                ClarificationKind::Impossible,
                format!(
                    "{label} is {} the {what}, and there is no free point near it.",
                    if inside { "inside" } else { "too close to" }
                ),
                vec![],
            ));
        }
    };
    Err(clarify(ClarificationKind::Confirm, question.0, vec![format!("go to {}", point_label(question.1))]))
}

/// The solid thing (or wall) the robot's disc of radius `r` at `p` would touch, and whether `p`
/// lies inside it.
fn blocker(model: &WorldModel, p: [f64; 2], r: f64) -> Option<(String, bool)> {
    let q = ferrobot_core::Vec2::new(p[0], p[1]);
    for s in &model.solids {
        let pose = ferrobot_core::Pose2::new(s.pose[0], s.pose[1], s.pose[2]);
        if s.shape.contains(&pose, q) {
            return Some((s.name.clone(), true));
        }
        if s.shape.distance_to(&pose, q) < r {
            return Some((s.name.clone(), false));
        }
    }
    let [x0, y0, x1, y1] = model.bounds?;
    let wall = (p[0] - x0).min(x1 - p[0]).min(p[1] - y0).min(y1 - p[1]);
    (wall < r).then(|| ("wall".to_string(), false))
}

/// The free point nearest `p` on a 5 cm grid (so the offer reads as round numbers), within 1.5 m.
fn nearest_free(model: &WorldModel, p: [f64; 2], r: f64) -> Option<[f64; 2]> {
    const STEP_M: f64 = 0.05;
    let base = [(p[0] / STEP_M).round() * STEP_M, (p[1] / STEP_M).round() * STEP_M];
    let [x0, y0, x1, y1] = model.bounds?;
    let mut best: Option<([f64; 2], f64)> = None;
    for i in -30i32..=30 {
        for j in -30i32..=30 {
            let q = [base[0] + f64::from(i) * STEP_M, base[1] + f64::from(j) * STEP_M];
            let q = [(q[0] * 100.0).round() / 100.0, (q[1] * 100.0).round() / 100.0];
            let d = (q[0] - p[0]).hypot(q[1] - p[1]);
            if best.is_some_and(|(_, b)| d >= b) || !(x0..=x1).contains(&q[0]) || !(y0..=y1).contains(&q[1]) {
                continue;
            }
            if blocker(model, q, r).is_none() {
                best = Some((q, d));
            }
        }
    }
    best.map(|(q, _)| q)
}

struct Resolver<'a> {
    model: &'a WorldModel,
    /// Where the robot will be when the next step starts.
    here: [f64; 2],
    /// What it will hold.
    holding: Option<String>,
    ctx: Context,
    /// The query of the last "which one?" answer, for [`Context::pending`].
    ambiguous: std::cell::RefCell<Option<ObjectQuery>>,
    /// Where earlier steps of this command will have put objects ("take the book to the
    /// kitchen, then put the dumbbell next to it": next to where the book will be).
    moved: std::collections::HashMap<String, [f64; 2]>,
}

impl<'a> Resolver<'a> {
    fn step(&mut self, step: &Step) -> Result<Vec<Action>, Clarification> {
        match step {
            Step::Pick { object } => self.pick(object),
            Step::Place { object: None, target } => {
                if let Some(held) = self.holding.clone() {
                    let obj = self.object_named(&held);
                    let (to, loc) = self.destination(target, obj)?;
                    self.holding = None;
                    self.here = to.point;
                    self.ctx.remember_objects(&[held]);
                    self.ctx.remember_place(loc);
                    return Ok(vec![Action::PlaceHeld { to }]);
                }
                if self.ctx.objects.is_empty() {
                    return Err(clarify(
                        ClarificationKind::NoContext,
                        "I'm not holding anything and nothing was mentioned before, so I don't know what to put down; say e.g. 'put the red ball in the red bin'.",
                        vec!["put the red ball in the red bin".into()],
                    ));
                }
                let mut objs = Vec::new();
                for q in self.ctx.objects.clone() {
                    objs.extend(self.select(&q, "move")?);
                }
                let strict = objs.len() == 1;
                self.deliver(objs, target, strict)
            }
            Step::Place { object: Some(q), target } | Step::Bring { object: q, target } => {
                let objs = self.select(q, if matches!(step, Step::Bring { .. }) { "bring" } else { "move" })?;
                let strict = q.selector != Selector::All;
                self.deliver(objs, target, strict)
            }
            Step::Sort { objects } => self.sort(objects),
            Step::Navigate { target } => {
                let (to, loc) = self.destination(target, None)?;
                self.here = to.point;
                self.ctx.remember_place(loc);
                Ok(vec![Action::GoTo { to, follow_line: false }])
            }
            Step::FollowLine { target } => self.follow_line(target),
            Step::Find { object } => self.find(object),
            Step::Stop => Ok(vec![Action::Stop]),
            Step::Wait { seconds } => {
                if !seconds.is_finite() || *seconds < 0.0 {
                    return Err(clarify(
                        ClarificationKind::Unparsed,
                        format!("I can't wait {seconds} s: a wait is a finite, non-negative number of seconds."),
                        vec![format!("wait {DEFAULT_WAIT_S} seconds")],
                    ));
                }
                Ok(vec![Action::Wait { seconds: *seconds }])
            }
            Step::Return => {
                let (to, _) = self.destination(&Location::Home, None)?;
                self.here = to.point;
                Ok(vec![Action::GoTo { to, follow_line: false }])
            }
            Step::Charge => {
                let (at, loc) = self.destination(&Location::Dock, None)?;
                self.here = at.point;
                self.ctx.remember_place(loc);
                Ok(vec![Action::Dock { at }])
            }
        }
    }

    fn object_named(&self, name: &str) -> Option<&'a ObjectInfo> {
        let n = norm(name);
        self.model.objects.iter().find(|o| norm(&o.name) == n)
    }

    fn need_arm(&self, verb: &str) -> Result<(), Clarification> {
        if self.model.robot.has_arm {
            Ok(())
        } else {
            Err(clarify(
                ClarificationKind::Impossible,
                format!("I can't {verb} anything: {} has no arm or gripper.", self.model.robot.name),
                vec!["go to n4".into(), "find the red ball".into()],
            ))
        }
    }

    fn not_graspable(o: &ObjectInfo) -> Clarification {
        clarify(
            ClarificationKind::Impossible,
            format!(
                "I can't lift {}: it is not graspable ({} kg, {} m across).",
                o.name,
                num(o.mass_kg),
                num(o.size_m)
            ),
            vec![format!("go to {}", o.name), format!("find the {}", describe_object(o))],
        )
    }

    fn holding_other(&self, held: &str) -> Clarification {
        clarify(
            ClarificationKind::Impossible,
            format!(
                "I'm holding {held}; I can hold one thing at a time, so put it down first (e.g. 'put it in its bin')."
            ),
            vec!["put it in its bin".into(), "put it at n0".into()],
        )
    }

    fn pick(&mut self, q: &ObjectQuery) -> Result<Vec<Action>, Clarification> {
        self.need_arm("pick up")?;
        let objs = self.select(q, "lift")?;
        if objs.len() > 1 {
            let what = describe(q, true);
            return Err(clarify(
                ClarificationKind::Impossible,
                format!(
                    "I can hold one thing at a time, and there are {} {what}; say 'put all {what} in their bins' or 'pick up the nearest {}'.",
                    objs.len(),
                    describe(q, false)
                ),
                vec![format!("put all {what} in their bins"), format!("pick up the nearest {}", describe(q, false))],
            ));
        }
        let Some(o) = objs.first().copied() else {
            return Err(self.not_found(q));
        };
        if let Some(held) = &self.holding {
            if norm(held) == norm(&o.name) {
                return Err(clarify(
                    ClarificationKind::Impossible,
                    format!("I'm already holding {held}."),
                    vec!["put it in its bin".into()],
                ));
            }
            return Err(self.holding_other(held));
        }
        if !o.graspable {
            return Err(Self::not_graspable(o));
        }
        self.holding = Some(o.name.clone());
        self.here = o.position;
        self.ctx.remember_objects(&[o.name.as_str()]);
        Ok(vec![Action::Pick { object: o.name.clone() }])
    }

    /// Put `objs` at `target`. `strict`: the person meant these objects (errors are errors);
    /// otherwise ("all …") objects that cannot go are skipped, and only an empty result fails.
    fn deliver(
        &mut self,
        objs: Vec<&'a ObjectInfo>,
        target: &Location,
        strict: bool,
    ) -> Result<Vec<Action>, Clarification> {
        self.need_arm("move")?;
        if let Some(held) = &self.holding
            && !objs.iter().any(|o| norm(&o.name) == norm(held))
        {
            return Err(self.holding_other(held));
        }
        let mut actions = Vec::new();
        let mut items = Vec::new();
        let mut skipped: Vec<Clarification> = Vec::new();
        let mut names = Vec::new();
        let mut last_loc = None;
        let mut last_point = self.here;
        for o in objs {
            let held = self.holding.as_deref().is_some_and(|h| norm(h) == norm(&o.name));
            if !held && !o.graspable {
                if strict {
                    return Err(Self::not_graspable(o));
                }
                skipped.push(Self::not_graspable(o));
                continue;
            }
            let (to, loc) = match self.destination(target, Some(o)) {
                Ok(d) => d,
                Err(e) if strict => return Err(e),
                Err(e) => {
                    skipped.push(e);
                    continue;
                }
            };
            if to.bin.is_some() && o.in_bin.as_deref().map(norm) == to.bin.as_deref().map(norm) {
                let c =
                    clarify(ClarificationKind::NotFound, format!("{} is already in {}.", o.name, to.label), Vec::new());
                if strict {
                    return Err(c);
                }
                skipped.push(c);
                continue;
            }
            names.push(o.name.clone());
            last_point = to.point;
            last_loc = Some(loc);
            if held {
                self.holding = None;
                actions.push(Action::PlaceHeld { to });
            } else {
                items.push(Delivery { object: o.name.clone(), to });
            }
        }
        if actions.is_empty() && items.is_empty() {
            return Err(nothing_left(skipped));
        }
        if !items.is_empty() {
            actions.push(Action::Deliver { items });
        }
        self.here = last_point;
        self.ctx.remember_objects(&names);
        if let Some(loc) = last_loc {
            self.ctx.remember_place(loc);
        }
        Ok(actions)
    }

    fn sort(&mut self, q: &ObjectQuery) -> Result<Vec<Action>, Clarification> {
        let objs = match self.select(q, "sort") {
            Ok(o) => o,
            Err(e) if e.kind == ClarificationKind::NotFound => {
                return Err(clarify(
                    e.kind,
                    format!("There is nothing to sort: {}", lower_first(&e.error)),
                    e.suggestions,
                ));
            }
            Err(e) => return Err(e),
        };
        let target = Location::Bin { name: None, colour: None };
        self.deliver(objs, &target, false).map_err(|e| {
            if e.error.starts_with("Nothing") {
                e
            } else {
                clarify(e.kind, format!("There is nothing I can sort: {}", lower_first(&e.error)), e.suggestions)
            }
        })
    }

    fn follow_line(&mut self, target: &Location) -> Result<Vec<Action>, Clarification> {
        let nodes: Vec<_> = self.model.places.iter().filter(|p| p.kind == PlaceKind::LineNode).collect();
        if nodes.is_empty() {
            return Err(clarify(
                ClarificationKind::Impossible,
                "There is no floor line in this world to follow; say 'go to …' instead.",
                vec!["go to (1, 1)".into()],
            ));
        }
        let (to, _) = self.destination(target, None)?;
        // The line ends at nodes: go to the node closest to what was asked.
        let node = nodes
            .iter()
            .min_by(|a, b| dist(a.position, to.point).total_cmp(&dist(b.position, to.point)).then(a.name.cmp(&b.name)))
            .copied();
        let Some(node) = node else {
            return Err(clarify(ClarificationKind::Impossible, "There is no floor line in this world.", Vec::new()));
        };
        let to = Destination { label: node.name.clone(), point: node.position, bin: None };
        self.here = to.point;
        self.ctx.remember_place(Location::Place { name: node.name.clone() });
        Ok(vec![Action::GoTo { to, follow_line: true }])
    }

    fn find(&mut self, q: &ObjectQuery) -> Result<Vec<Action>, Clarification> {
        let mut cands: Vec<&ObjectInfo> = self.model.objects.iter().filter(|o| matches(q, o)).collect();
        cands = size_filter(q.size, cands);
        cands = self.about_filter(q, cands)?;
        let mut here = self.here;
        if let Some(near) = &q.near {
            let (d, _) = self.destination(near, None)?;
            if matches!(q.selector, Selector::Nearest | Selector::Farthest) {
                here = d.point;
            } else {
                cands = near_or_closest(cands, d.point);
            }
        }
        if cands.is_empty() {
            if let Some(c) = self.fixture(q, "look for") {
                return Err(c);
            }
            // Ground truth is complete: what it lacks does not exist. Perception may simply not
            // have seen it yet, so the robot goes looking.
            if self.model.source == crate::world_model::ModelSource::GroundTruth {
                return Err(self.not_found(q));
            }
        }
        match q.selector {
            Selector::Farthest => cands
                .sort_by(|a, b| dist(b.position, here).total_cmp(&dist(a.position, here)).then(a.name.cmp(&b.name))),
            Selector::LeftMost => cands.sort_by(|a, b| {
                self.lateral(b.position).total_cmp(&self.lateral(a.position)).then(a.name.cmp(&b.name))
            }),
            Selector::RightMost => cands.sort_by(|a, b| {
                self.lateral(a.position).total_cmp(&self.lateral(b.position)).then(a.name.cmp(&b.name))
            }),
            _ => cands
                .sort_by(|a, b| dist(a.position, here).total_cmp(&dist(b.position, here)).then(a.name.cmp(&b.name))),
        }
        let candidates: Vec<String> = cands.iter().map(|o| o.name.clone()).collect();
        if !candidates.is_empty() {
            self.ctx.remember_objects(&candidates);
        }
        Ok(vec![Action::Find { query: q.clone(), candidates }])
    }

    /// How far `p` lies to the left of the robot as it stands at the start of the task (m):
    /// "left-most" and "right-most" are in the robot's frame (REP-103: +y is left).
    fn lateral(&self, p: [f64; 2]) -> f64 {
        let [x0, y0, yaw] = self.model.robot.pose;
        let (s, c) = yaw.sin_cos();
        -(p[0] - x0) * s + (p[1] - y0) * c
    }

    /// A query naming one of the world's fixtures ("the table" when the model lists tables).
    fn fixture(&self, q: &ObjectQuery, verb: &str) -> Option<Clarification> {
        let word = q.kind.as_deref().or(q.name.as_deref())?;
        let is_fixture = self.model.fixtures.iter().any(|f| norm(f) == norm(word) || same_kind(&norm(f), word));
        is_fixture.then(|| {
            clarify(
                ClarificationKind::Impossible,
                format!("I can't {verb} the {word}: it is a fixed part of this world."),
                self.visible_suggestions(),
            )
        })
    }

    fn visible(&self) -> Vec<String> {
        let mut seen: Vec<String> = Vec::new();
        for o in &self.model.objects {
            let d = describe_object(o);
            if !seen.contains(&d) {
                seen.push(d);
            }
        }
        seen
    }

    fn visible_suggestions(&self) -> Vec<String> {
        self.visible().into_iter().take(5).map(|d| format!("the {d}")).collect()
    }

    fn not_found(&self, q: &ObjectQuery) -> Clarification {
        let what = if q.name.is_some() {
            format!("anything called '{}'", describe(q, false))
        } else if q.selector == Selector::All {
            format!("any {}", describe(q, true))
        } else {
            let d = describe(q, false);
            let article = if d.starts_with(['a', 'e', 'i', 'o', 'u']) { "an" } else { "a" };
            format!("{article} {d}")
        };
        let near = q.near.as_deref().map(|l| format!(" {}", location_words(l))).unwrap_or_default();
        let visible = self.visible();
        let typo =
            q.name.as_deref().and_then(|n| closest_name(&norm(n), self.model.objects.iter().map(|o| o.name.as_str())));
        let hint = typo.map(|t| format!(" — did you mean '{t}'?")).unwrap_or_else(|| ";".into());
        let error = if visible.is_empty() {
            format!("I can't see {what}{near}; I can't see any objects at all.")
        } else {
            format!("I can't see {what}{near}{hint} I can see: {}.", visible.join(", "))
        };
        let mut suggestions: Vec<String> = typo.iter().map(|t| t.to_string()).collect();
        suggestions.extend(self.visible_suggestions());
        clarify(ClarificationKind::NotFound, error, suggestions)
    }

    /// The objects `q` means, by its selector. `verb` words an impossible answer.
    fn select(&self, q: &ObjectQuery, verb: &str) -> Result<Vec<&'a ObjectInfo>, Clarification> {
        let base: Vec<&'a ObjectInfo> =
            size_filter(q.size, self.model.objects.iter().filter(|o| matches(q, o)).collect());
        if let Some(book) = self.as_book(q, &base) {
            return self.select(&book, verb);
        }
        let base = self.about_filter(q, base)?;
        let mut cands = base.clone();
        let mut here = self.here;
        if let Some(near) = &q.near {
            let (d, _) = self.destination(near, None)?;
            if matches!(q.selector, Selector::Nearest | Selector::Farthest) {
                // "the ball closest to the dock": distance from the dock, every ball a candidate.
                here = d.point;
            } else {
                cands = near_or_closest(cands, d.point);
            }
        }
        if cands.is_empty() {
            if let Some(c) = self.fixture(q, verb) {
                return Err(c);
            }
            return Err(self.not_found(q));
        }
        // "the closest object" to pick up means the closest one that can be lifted.
        if verb != "go next to"
            && !matches!(q.selector, Selector::The | Selector::All)
            && cands.iter().any(|o| o.graspable)
        {
            cands.retain(|o| o.graspable);
        }
        let by = |key: &dyn Fn(&ObjectInfo) -> f64| -> Vec<&'a ObjectInfo> {
            let best = cands.iter().copied().min_by(|a, b| {
                key(a)
                    .total_cmp(&key(b))
                    .then(dist(a.position, here).total_cmp(&dist(b.position, here)))
                    .then(a.name.cmp(&b.name))
            });
            best.into_iter().collect()
        };
        Ok(match q.selector {
            Selector::All => cands,
            Selector::Any | Selector::Nearest => by(&|o| dist(o.position, here)),
            Selector::Farthest => by(&|o| -dist(o.position, here)),
            Selector::LeftMost => by(&|o| -self.lateral(o.position)),
            Selector::RightMost => by(&|o| self.lateral(o.position)),
            Selector::The if cands.len() == 1 => cands,
            Selector::The => {
                *self.ambiguous.borrow_mut() = Some(q.clone());
                return Err(self.ambiguous(q, &base, &cands));
            }
        })
    }

    /// "the Asimov", "the Dune": a type word no object has, in a world with titled books, is
    /// what a book is about or its title or author.
    fn as_book(&self, q: &ObjectQuery, matched: &[&ObjectInfo]) -> Option<ObjectQuery> {
        let word = q.kind.as_deref()?;
        let titled = self.model.objects.iter().any(|o| o.title.is_some());
        (matched.is_empty() && q.about.is_none() && titled && !crate::lang::is_kind_word(word)).then(|| ObjectQuery {
            kind: Some("book".into()),
            about: Some(word.to_string()),
            ..q.clone()
        })
    }

    /// "the book about swarms", "the Asimov": the books among `cands` whose title answers
    /// `q.about` through the library's search, best first — all that answer for "all", else the
    /// best one. Two that answer equally well get a question naming both titles; none gets "I
    /// can't see a book about …" with the titles that are here and the catalogue's own answer.
    fn about_filter<'o>(
        &self,
        q: &ObjectQuery,
        cands: Vec<&'o ObjectInfo>,
    ) -> Result<Vec<&'o ObjectInfo>, Clarification> {
        let Some(about) = q.about.as_deref() else { return Ok(cands) };
        let titled: Vec<&'o ObjectInfo> = cands.iter().copied().filter(|o| o.title.is_some()).collect();
        let titles: Vec<&str> = titled.iter().filter_map(|o| o.title.as_deref()).collect();
        let answer = crate::library::titles_about(about, &titles);
        if answer.ranked.is_empty() {
            let here = if titles.is_empty() {
                "I can't read a title on any of them".to_string()
            } else {
                format!("the books here are {}", titles.iter().map(|t| format!("'{t}'")).collect::<Vec<_>>().join(", "))
            };
            let catalogue = answer
                .catalogue_best
                .map(|b| format!(" (the catalogue's best match is '{b}', which is not here)"))
                .unwrap_or_default();
            return Err(clarify(
                ClarificationKind::NotFound,
                format!("I can't see a book about {about}: {here}{catalogue}."),
                titles.iter().map(|t| format!("the book called {t}")).collect(),
            ));
        }
        if q.selector == Selector::All {
            return Ok(answer.ranked.iter().map(|&k| titled[k]).collect());
        }
        let ties: Vec<&str> = answer.ranked[..answer.tied].iter().map(|&k| titles[k]).collect();
        if ties.len() > 1 && q.selector == Selector::The {
            *self.ambiguous.borrow_mut() = Some(q.clone());
            let listed = ties.iter().map(|t| format!("'{t}'")).collect::<Vec<_>>().join(" or ");
            return Err(clarify(
                ClarificationKind::Ambiguous,
                format!("More than one book here is about {about}: {listed}. Which one?"),
                ties.iter().map(|t| format!("the book called {t}")).collect(),
            ));
        }
        Ok(vec![titled[answer.ranked[0]]])
    }

    fn ambiguous(&self, q: &ObjectQuery, base: &[&ObjectInfo], cands: &[&ObjectInfo]) -> Clarification {
        let plain = ObjectQuery { near: None, selector: Selector::The, ..q.clone() };
        let what = describe(&plain, false);
        let mut choices = Vec::new();
        let mut suggestions = Vec::new();
        for c in cands {
            let landmark = self.singling_landmark(c, base);
            let words = match &landmark {
                Some(name) => format!("near {name}"),
                None => format!("at {}", point_label(c.position)),
            };
            choices.push(format!("the one {words}"));
            suggestions.push(format!("the {what} {words}"));
        }
        let question = match choices.len() {
            0 | 1 => choices.join(""),
            n => format!("{} or {}", choices[..n - 1].join(", "), choices[n - 1]),
        };
        clarify(
            ClarificationKind::Ambiguous,
            format!("There are {} {} — {question}?", cands.len(), describe(&plain, true)),
            suggestions,
        )
    }

    /// The closest landmark (place or bin) whose "near" picks `c` alone out of `base`.
    fn singling_landmark(&self, c: &ObjectInfo, base: &[&ObjectInfo]) -> Option<String> {
        let mut landmarks: Vec<(&str, [f64; 2])> = self
            .model
            .places
            .iter()
            .map(|p| (p.name.as_str(), p.position))
            .chain(self.model.bins.iter().map(|b| (b.name.as_str(), b.position)))
            // Only names the parser reads back as one word.
            .filter(|(n, _)| !n.is_empty() && n.chars().all(|ch| ch.is_alphanumeric() || ch == '_'))
            .collect();
        landmarks.sort_by(|a, b| dist(a.1, c.position).total_cmp(&dist(b.1, c.position)).then(a.0.cmp(b.0)));
        landmarks.into_iter().find_map(|(name, p)| {
            let kept = near_filter(base.to_vec(), p);
            (kept.len() == 1 && kept[0].name == c.name).then(|| name.to_string())
        })
    }

    /// Where a location is. `object` is what will be put there (for "its bin").
    fn destination(
        &self,
        loc: &Location,
        object: Option<&ObjectInfo>,
    ) -> Result<(Destination, Location), Clarification> {
        match loc {
            Location::Home => {
                let h = self.model.robot.home;
                Ok((Destination { label: "home".into(), point: [h[0], h[1]], bin: None }, Location::Home))
            }
            Location::Dock => {
                let dock = self
                    .model
                    .places
                    .iter()
                    .find(|p| p.kind == PlaceKind::Dock)
                    .or_else(|| self.model.places.iter().find(|p| norm(&p.name) == "dock"));
                match dock {
                    Some(p) => {
                        Ok((Destination { label: p.name.clone(), point: p.position, bin: None }, Location::Dock))
                    }
                    None => Err(clarify(
                        ClarificationKind::NotFound,
                        "There is no charging dock in this world.",
                        vec!["go home".into()],
                    )),
                }
            }
            Location::There => match self.ctx.place.clone() {
                Some(Location::There) | None => Err(clarify(
                    ClarificationKind::NoContext,
                    "I don't know where 'there' is yet: name a place first, e.g. 'go to n4'.",
                    vec!["go to n4".into()],
                )),
                Some(p) => self.destination(&p, object),
            },
            Location::Point { x, y } => {
                if !x.is_finite() || !y.is_finite() {
                    return Err(clarify(
                        ClarificationKind::Unparsed,
                        format!("({x}, {y}) is not a point I can drive to."),
                        vec!["go to (1, 1)".into()],
                    ));
                }
                let p = [*x, *y];
                check_point(self.model, p)?;
                Ok((Destination { label: point_label(p), point: p, bin: None }, Location::Point { x: *x, y: *y }))
            }
            Location::Bin { name: Some(name), .. } => {
                let n = norm(name);
                match self.model.bins.iter().find(|b| norm(&b.name) == n) {
                    Some(b) => Ok(self.bin_destination(b)),
                    None => Err(self.no_bin(&format!("There is no bin called '{name}'"))),
                }
            }
            Location::Bin { name: None, colour: Some(c) } => self.bin_of_colour(c),
            Location::Bin { name: None, colour: None } => match object {
                Some(o) => match &o.colour {
                    Some(c) => self.bin_of_colour(c).map_err(|e| {
                        if e.kind == ClarificationKind::NotFound {
                            clarify(
                                ClarificationKind::Impossible,
                                format!(
                                    "{} is {c}, but there is no {c} bin to put it in; bins: {}.",
                                    o.name,
                                    self.bin_list()
                                ),
                                e.suggestions,
                            )
                        } else {
                            e
                        }
                    }),
                    None if self.model.bins.len() == 1 => Ok(self.bin_destination(&self.model.bins[0])),
                    None => Err(clarify(
                        ClarificationKind::Impossible,
                        format!(
                            "{} has no colour, so I don't know which bin it belongs in; bins: {}.",
                            o.name,
                            self.bin_list()
                        ),
                        self.model.bins.iter().map(|b| format!("put it in {}", b.name)).collect(),
                    )),
                },
                None => match self.model.bins.len() {
                    0 => Err(self.no_bin("There are no bins in this world")),
                    1 => Ok(self.bin_destination(&self.model.bins[0])),
                    n => Err(clarify(
                        ClarificationKind::Ambiguous,
                        format!("There are {n} bins — which one? {}.", self.bin_list()),
                        self.model.bins.iter().map(|b| format!("the {}", bin_words(b))).collect(),
                    )),
                },
            },
            Location::Place { name } => self.named_place(name),
            Location::NextTo { object: q } if q.kind.as_deref().is_some_and(|k| k == "bin" || k == "bins") => {
                let bin = Location::Bin { name: q.name.clone(), colour: q.colour.clone() };
                let (d, _) = self.destination(&bin, object)?;
                let point = self.beside(d.point);
                Ok((
                    Destination { label: format!("next to {}", d.label), point, bin: None },
                    Location::Point { x: point[0], y: point[1] },
                ))
            }
            Location::NextTo { object: q } => {
                // A name may be a place or bin as well as an object ("next to n4").
                if let Some(name) = &q.name
                    && self.object_named(name).is_none()
                {
                    let (d, _) = self.named_place(name)?;
                    let point = self.beside(d.point);
                    let label = format!("next to {}", d.label);
                    return Ok((Destination { label, point, bin: None }, Location::Point { x: point[0], y: point[1] }));
                }
                let objs = self.select(
                    &ObjectQuery {
                        selector: if q.selector == Selector::All { Selector::The } else { q.selector },
                        ..q.clone()
                    },
                    "go next to",
                )?;
                let Some(o) = objs.first() else {
                    return Err(self.not_found(q));
                };
                let point = self.beside(self.moved.get(&o.name).copied().unwrap_or(o.position));
                Ok((
                    Destination { label: format!("next to {}", o.name), point, bin: None },
                    Location::Point { x: point[0], y: point[1] },
                ))
            }
        }
    }

    /// A point [`NEXT_TO_OFFSET_M`] from `p` towards where the robot is.
    fn beside(&self, p: [f64; 2]) -> [f64; 2] {
        let (dx, dy) = (self.here[0] - p[0], self.here[1] - p[1]);
        let d = dx.hypot(dy);
        if d < 1e-9 {
            return [p[0] - NEXT_TO_OFFSET_M, p[1]];
        }
        let k = NEXT_TO_OFFSET_M.min(d) / d;
        [p[0] + dx * k, p[1] + dy * k]
    }

    fn named_place(&self, name: &str) -> Result<(Destination, Location), Clarification> {
        let n = norm(name);
        if let Some(p) = self.model.places.iter().find(|p| norm(&p.name) == n) {
            return Ok((
                Destination { label: p.name.clone(), point: p.position, bin: None },
                Location::Place { name: p.name.clone() },
            ));
        }
        if let Some(b) = self.model.bins.iter().find(|b| norm(&b.name) == n) {
            return Ok(self.bin_destination(b));
        }
        if n == "shelf" || n == "shelves" {
            let shelves: Vec<_> = self.model.places.iter().filter(|p| p.kind == PlaceKind::Shelf).collect();
            // Where shelves are drop zones ("top shelf" of the arm world), "the shelf" is the
            // one such zone.
            let shelf_bins: Vec<_> = self.model.bins.iter().filter(|b| norm(&b.name).ends_with("shelf")).collect();
            if shelves.is_empty() && shelf_bins.len() == 1 {
                return Ok(self.bin_destination(shelf_bins[0]));
            }
            match shelves.len() {
                0 => {}
                1 => {
                    let p = shelves[0];
                    return Ok((
                        Destination { label: p.name.clone(), point: p.position, bin: None },
                        Location::Place { name: p.name.clone() },
                    ));
                }
                k => {
                    let names: Vec<String> = shelves.iter().map(|p| p.name.clone()).collect();
                    return Err(clarify(
                        ClarificationKind::Ambiguous,
                        format!("There are {k} shelves — {}?", names.join(" or ")),
                        names,
                    ));
                }
            }
        }
        if let Some(o) = self.object_named(name) {
            let point = self.beside(self.moved.get(&o.name).copied().unwrap_or(o.position));
            return Ok((
                Destination { label: format!("next to {}", o.name), point, bin: None },
                Location::Point { x: point[0], y: point[1] },
            ));
        }
        let mut known: Vec<&str> = self.model.places.iter().map(|p| p.name.as_str()).collect();
        known.extend(self.model.bins.iter().map(|b| b.name.as_str()));
        let list = if known.is_empty() { "none".to_string() } else { known.join(", ") };
        let near = closest_name(&n, known.iter().copied());
        let mut suggestions: Vec<String> = near.iter().map(|k| format!("go to {k}")).collect();
        suggestions.extend(known.iter().filter(|k| Some(**k) != near).take(5).map(|k| format!("go to {k}")));
        let hint = near.map(|k| format!(" — did you mean '{k}'?")).unwrap_or_else(|| ";".into());
        Err(clarify(
            ClarificationKind::NotFound,
            format!("I don't know a place called '{name}'{hint} places I know: {list}."),
            suggestions,
        ))
    }

    fn bin_destination(&self, b: &crate::world_model::BinInfo) -> (Destination, Location) {
        (
            Destination { label: b.name.clone(), point: b.position, bin: Some(b.name.clone()) },
            Location::Bin { name: Some(b.name.clone()), colour: None },
        )
    }

    fn bin_list(&self) -> String {
        if self.model.bins.is_empty() {
            return "none".into();
        }
        self.model.bins.iter().map(bin_words).collect::<Vec<_>>().join(", ")
    }

    fn no_bin(&self, what: &str) -> Clarification {
        clarify(
            ClarificationKind::NotFound,
            format!("{what}; bins: {}.", self.bin_list()),
            self.model.bins.iter().map(|b| format!("the {}", bin_words(b))).collect(),
        )
    }

    fn bin_of_colour(&self, colour: &str) -> Result<(Destination, Location), Clarification> {
        let bins: Vec<_> =
            self.model.bins.iter().filter(|b| b.colour.as_deref().is_some_and(|c| same_colour(c, colour))).collect();
        match bins.len() {
            0 => Err(self.no_bin(&format!("There is no {colour} bin"))),
            1 => Ok(self.bin_destination(bins[0])),
            n => Err(clarify(
                ClarificationKind::Ambiguous,
                format!(
                    "There are {n} {colour} bins — {}?",
                    bins.iter().map(|b| b.name.as_str()).collect::<Vec<_>>().join(" or ")
                ),
                bins.iter().map(|b| b.name.clone()).collect(),
            )),
        }
    }
}

/// The name in `names` closest to `name` by edit distance, when it is close enough to be a typo
/// (a third of the name's length, at least 1).
fn closest_name<'n>(name: &str, names: impl Iterator<Item = &'n str>) -> Option<&'n str> {
    let limit = (name.chars().count() / 3).max(1);
    let names: Vec<&'n str> = names.collect();
    let normed: Vec<String> = names.iter().map(|k| norm(k)).collect();
    let best = closest(name, normed.iter().map(String::as_str), limit)?;
    // The first name of that spelling: `closest` keeps the first of equally near candidates.
    normed.iter().position(|n| n == best).map(|i| names[i])
}

fn bin_words(b: &crate::world_model::BinInfo) -> String {
    match &b.colour {
        Some(c) => format!("{} ({c})", b.name),
        None => b.name.clone(),
    }
}

fn describe_object(o: &ObjectInfo) -> String {
    match &o.colour {
        Some(c) => format!("{c} {}", o.kind),
        None => o.kind.clone(),
    }
}

fn location_words(l: &Location) -> String {
    match l {
        Location::Bin { name: Some(n), .. } => format!("near {n}"),
        Location::Bin { colour: Some(c), .. } => format!("near the {c} bin"),
        Location::Bin { .. } => "near the bin".into(),
        Location::Place { name } => format!("near {name}"),
        Location::Point { x, y } => format!("near {}", point_label([*x, *y])),
        Location::NextTo { object } => format!("near the {}", describe(object, false)),
        Location::Home => "near home".into(),
        Location::Dock => "near the dock".into(),
        Location::There => "there".into(),
    }
}

fn lower_first(s: &str) -> String {
    if s.starts_with("I ") || s.starts_with("I'") {
        return s.to_string();
    }
    let mut c = s.chars();
    match c.next() {
        Some(f) => f.to_lowercase().collect::<String>() + c.as_str(),
        None => String::new(),
    }
}

fn nothing_left(skipped: Vec<Clarification>) -> Clarification {
    match skipped.len() {
        0 => clarify(ClarificationKind::NotFound, "Nothing matches.", Vec::new()),
        1 => skipped
            .into_iter()
            .next()
            .unwrap_or_else(|| clarify(ClarificationKind::NotFound, "Nothing matches.", Vec::new())),
        _ => {
            let kind = if skipped.iter().all(|c| c.kind == ClarificationKind::NotFound) {
                ClarificationKind::NotFound
            } else {
                ClarificationKind::Impossible
            };
            let reasons: Vec<String> = skipped.iter().map(|c| c.error.trim_end_matches('.').to_string()).collect();
            clarify(kind, format!("Nothing to do: {}.", reasons.join("; ")), Vec::new())
        }
    }
}
