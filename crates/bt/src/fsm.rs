//! A small typed finite-state machine: states, events, guarded transitions, entry/exit actions,
//! a transition table that prints and draws, and a record of events no transition handled.

use std::fmt::{Debug, Write as _};

type Guard<C> = Box<dyn Fn(&C) -> bool + Send>;
type Action<C> = Box<dyn FnMut(&mut C) + Send>;

/// One transition: `from --event [guard] / action--> to`.
pub struct FsmTransition<S, E, C> {
    from: S,
    event: E,
    to: S,
    guard: Option<(String, Guard<C>)>,
    action: Option<(String, Action<C>)>,
}

impl<S: Copy, E: Copy, C> FsmTransition<S, E, C> {
    /// An unguarded transition.
    pub fn new(from: S, event: E, to: S) -> Self {
        FsmTransition { from, event, to, guard: None, action: None }
    }

    /// Adds a guard; `label` is what the table prints (`"retries < 3"`).
    pub fn guard(mut self, label: &str, guard: impl Fn(&C) -> bool + Send + 'static) -> Self {
        self.guard = Some((label.to_string(), Box::new(guard)));
        self
    }

    /// Adds an action run between the exit and the entry actions.
    pub fn action(mut self, label: &str, action: impl FnMut(&mut C) + Send + 'static) -> Self {
        self.action = Some((label.to_string(), Box::new(action)));
        self
    }
}

/// A row of the printable transition table.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct FsmTableRow {
    /// Source state.
    pub from: String,
    /// Event.
    pub event: String,
    /// Guard label (empty when unguarded).
    pub guard: String,
    /// Action label (empty when none).
    pub action: String,
    /// Target state.
    pub to: String,
}

/// An event the current state has no (enabled) transition for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Unhandled<S, E> {
    /// The state the machine was (and still is) in.
    pub state: S,
    /// The event.
    pub event: E,
    /// `true` when transitions for this event exist but every guard was false.
    pub guarded: bool,
}

/// A finite-state machine over state type `S`, event type `E` and context `C`.
///
/// Transitions are tried in the order they were added; the first whose guard holds fires: the
/// source's exit actions, the transition's action, then the target's entry actions (also for a
/// self-transition).
///
/// ```
/// use ferrobot_bt::{FsmTransition, StateMachine};
/// #[derive(Clone, Copy, Debug, PartialEq, Eq)]
/// enum Light { Red, Green }
/// let mut fsm = StateMachine::new(Light::Red, 0u32);
/// fsm.add(FsmTransition::new(Light::Red, "go", Light::Green).action("count", |n| *n += 1));
/// fsm.add(FsmTransition::new(Light::Green, "stop", Light::Red));
/// assert_eq!(fsm.fire("go"), Ok(Light::Green));
/// assert!(fsm.fire("go").is_err()); // no transition for "go" in Green: reported, state kept
/// assert_eq!((*fsm.state(), *fsm.context()), (Light::Green, 1));
/// ```
pub struct StateMachine<S, E, C> {
    state: S,
    context: C,
    transitions: Vec<FsmTransition<S, E, C>>,
    on_entry: Vec<(S, Action<C>)>,
    on_exit: Vec<(S, Action<C>)>,
    history: Vec<(S, E, S)>,
    unhandled: Vec<Unhandled<S, E>>,
}

impl<S, E, C> StateMachine<S, E, C>
where
    S: Copy + PartialEq + Debug,
    E: Copy + PartialEq + Debug,
{
    /// A machine in `initial` with `context`.
    pub fn new(initial: S, context: C) -> Self {
        StateMachine {
            state: initial,
            context,
            transitions: Vec::new(),
            on_entry: Vec::new(),
            on_exit: Vec::new(),
            history: Vec::new(),
            unhandled: Vec::new(),
        }
    }

    /// Adds a transition.
    pub fn add(&mut self, transition: FsmTransition<S, E, C>) -> &mut Self {
        self.transitions.push(transition);
        self
    }

    /// Runs `action` every time `state` is entered.
    pub fn on_entry(&mut self, state: S, action: impl FnMut(&mut C) + Send + 'static) -> &mut Self {
        self.on_entry.push((state, Box::new(action)));
        self
    }

    /// Runs `action` every time `state` is left.
    pub fn on_exit(&mut self, state: S, action: impl FnMut(&mut C) + Send + 'static) -> &mut Self {
        self.on_exit.push((state, Box::new(action)));
        self
    }

    /// Delivers `event`: the new state, or what was not handled (the state does not change).
    pub fn fire(&mut self, event: E) -> Result<S, Unhandled<S, E>> {
        let mut guarded = false;
        let mut chosen = None;
        for (i, t) in self.transitions.iter().enumerate() {
            if t.from == self.state && t.event == event {
                match &t.guard {
                    Some((_, guard)) if !guard(&self.context) => guarded = true,
                    _ => {
                        chosen = Some(i);
                        break;
                    }
                }
            }
        }
        let Some(index) = chosen else {
            let u = Unhandled { state: self.state, event, guarded };
            self.unhandled.push(u);
            return Err(u);
        };
        let from = self.state;
        let to = self.transitions[index].to;
        for (s, action) in &mut self.on_exit {
            if *s == from {
                action(&mut self.context);
            }
        }
        if let Some((_, action)) = &mut self.transitions[index].action {
            action(&mut self.context);
        }
        self.state = to;
        for (s, action) in &mut self.on_entry {
            if *s == to {
                action(&mut self.context);
            }
        }
        self.history.push((from, event, to));
        Ok(to)
    }

    /// The current state.
    pub fn state(&self) -> &S {
        &self.state
    }

    /// The context.
    pub fn context(&self) -> &C {
        &self.context
    }

    /// The context, mutably.
    pub fn context_mut(&mut self) -> &mut C {
        &mut self.context
    }

    /// Every transition taken: (from, event, to).
    pub fn history(&self) -> &[(S, E, S)] {
        &self.history
    }

    /// Every event that was not handled.
    pub fn unhandled(&self) -> &[Unhandled<S, E>] {
        &self.unhandled
    }

    /// The transition table, in the order transitions were added.
    pub fn table(&self) -> Vec<FsmTableRow> {
        self.transitions
            .iter()
            .map(|t| FsmTableRow {
                from: format!("{:?}", t.from),
                event: format!("{:?}", t.event),
                guard: t.guard.as_ref().map(|g| g.0.clone()).unwrap_or_default(),
                action: t.action.as_ref().map(|a| a.0.clone()).unwrap_or_default(),
                to: format!("{:?}", t.to),
            })
            .collect()
    }

    /// The table as Markdown.
    pub fn table_markdown(&self) -> String {
        let mut out = String::from("| from | event | guard | action | to |\n|---|---|---|---|---|\n");
        for r in self.table() {
            let _ = writeln!(out, "| {} | {} | {} | {} | {} |", r.from, r.event, r.guard, r.action, r.to);
        }
        out
    }

    /// The machine as Graphviz DOT (the current state is drawn bold).
    pub fn to_dot(&self) -> String {
        let mut out =
            String::from("digraph StateMachine {\n  rankdir=LR;\n  node [shape=ellipse, fontname=\"Helvetica\"];\n");
        let current = format!("{:?}", self.state);
        let mut states: Vec<String> = Vec::new();
        for r in self.table() {
            for s in [&r.from, &r.to] {
                if !states.contains(s) {
                    states.push(s.clone());
                }
            }
        }
        for s in &states {
            let style = if *s == current { ", style=bold" } else { "" };
            let _ = writeln!(out, "  \"{s}\" [label=\"{s}\"{style}];");
        }
        for r in self.table() {
            let mut label = r.event.clone();
            if !r.guard.is_empty() {
                let _ = write!(label, " [{}]", r.guard);
            }
            if !r.action.is_empty() {
                let _ = write!(label, " / {}", r.action);
            }
            let _ = writeln!(out, "  \"{}\" -> \"{}\" [label=\"{}\"];", r.from, r.to, label.replace('"', "'"));
        }
        out.push_str("}\n");
        out
    }
}
