//! Checking a [`TaskSpec`] that did not come from the parser (a language model, a JSON request)
//! against the world before anything moves.

use super::{Location, ObjectQuery, Step, TaskSpec};
use crate::error::TaskError;
use crate::lang::{COLOURS, same_kind};
use crate::world_model::WorldModel;

impl TaskSpec {
    /// Checks a spec from outside the parser (a language model, a JSON request) against `model`:
    /// at least one step, finite coordinates, non-negative finite waits, known colours and
    /// types, and object, bin and place names that exist in the world. "there" is refused: it
    /// needs a context a written spec does not have.
    pub fn validate(&self, model: &WorldModel) -> Result<(), TaskError> {
        if self.steps.is_empty() {
            return Err(TaskError::InvalidSpec { step: 0, message: "the spec has no steps".into() });
        }
        for (i, step) in self.steps.iter().enumerate() {
            let fail = |message: String| TaskError::InvalidSpec { step: i + 1, message };
            match step {
                Step::Pick { object } | Step::Find { object } => check_query(object, model).map_err(fail)?,
                Step::Sort { objects } => check_query(objects, model).map_err(fail)?,
                Step::Place { object, target } => {
                    if let Some(o) = object {
                        check_query(o, model).map_err(fail)?;
                    }
                    check_location(target, model).map_err(fail)?;
                }
                Step::Bring { object, target } => {
                    check_query(object, model).map_err(fail)?;
                    check_location(target, model).map_err(fail)?;
                }
                Step::Navigate { target } | Step::FollowLine { target } => {
                    check_location(target, model).map_err(fail)?
                }
                Step::Wait { seconds } => {
                    if !seconds.is_finite() || *seconds < 0.0 {
                        return Err(fail(format!("wait of {seconds} s: seconds must be finite and ≥ 0")));
                    }
                }
                Step::Stop | Step::Return | Step::Charge => {}
            }
        }
        Ok(())
    }
}

fn names_of(model: &WorldModel) -> String {
    model.objects.iter().map(|o| o.name.as_str()).collect::<Vec<_>>().join(", ")
}

fn check_query(q: &ObjectQuery, model: &WorldModel) -> Result<(), String> {
    if let Some(name) = &q.name
        && !model.objects.iter().any(|o| o.name.eq_ignore_ascii_case(name))
    {
        return Err(format!("unknown object '{name}' (objects: {})", names_of(model)));
    }
    if let Some(c) = &q.colour {
        let c = c.to_lowercase();
        if !COLOURS.contains(&c.as_str())
            && c != "gray"
            && !model.objects.iter().any(|o| o.colour.as_deref() == Some(c.as_str()))
        {
            return Err(format!("unknown colour '{c}' (colours: {})", COLOURS.join(", ")));
        }
    }
    if let Some(k) = &q.kind {
        let k = k.to_lowercase();
        let known = crate::lang::is_kind_word(&k)
            || model.objects.iter().any(|o| same_kind(&o.kind.to_lowercase(), &k))
            || (k == "bin" && !model.bins.is_empty());
        if !known {
            let mut kinds: Vec<&str> = model.objects.iter().map(|o| o.kind.as_str()).collect();
            kinds.sort_unstable();
            kinds.dedup();
            return Err(format!("unknown object type '{k}' (types here: {})", kinds.join(", ")));
        }
    }
    if let Some(near) = &q.near {
        check_location(near, model)?;
    }
    Ok(())
}

fn check_location(l: &Location, model: &WorldModel) -> Result<(), String> {
    match l {
        Location::Bin { name: Some(n), .. } => {
            if !model.bins.iter().any(|b| b.name.eq_ignore_ascii_case(n)) {
                let bins: Vec<&str> = model.bins.iter().map(|b| b.name.as_str()).collect();
                return Err(format!("unknown bin '{n}' (bins: {})", bins.join(", ")));
            }
        }
        Location::Bin { name: None, colour: Some(c) } => {
            if !model.bins.iter().any(|b| b.colour.as_deref().is_some_and(|bc| bc.eq_ignore_ascii_case(c))) {
                return Err(format!("there is no {c} bin"));
            }
        }
        Location::Bin { .. } | Location::Home | Location::Dock => {}
        Location::Place { name } => {
            let known = model.places.iter().any(|p| p.name.eq_ignore_ascii_case(name))
                || model.bins.iter().any(|b| b.name.eq_ignore_ascii_case(name))
                || model.objects.iter().any(|o| o.name.eq_ignore_ascii_case(name));
            if !known {
                let places: Vec<&str> = model.places.iter().map(|p| p.name.as_str()).collect();
                return Err(format!("unknown place '{name}' (places: {})", places.join(", ")));
            }
        }
        Location::Point { x, y } => {
            if !x.is_finite() || !y.is_finite() {
                return Err(format!("point ({x}, {y}) is not finite"));
            }
        }
        Location::NextTo { object } => check_query(object, model)?,
        Location::There => return Err("'there' needs a context; name the place".into()),
    }
    Ok(())
}
