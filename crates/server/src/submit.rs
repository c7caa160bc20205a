//! Taking a command: the checks on its text and session, the parser, and the queue. Shared by
//! `POST /api/v1/tasks` (typed) and `POST /api/v1/speech` (spoken), so a spoken command is the
//! same task a typed one is.

use ferrobot_task::TaskSpec;

use crate::body::MAX_COMMAND_CHARS;
use crate::db::Task;
use crate::error::ApiError;
use crate::runner::Parsed;
use crate::state::Shared;

pub(crate) fn check_command(command: &str) -> Result<&str, ApiError> {
    let trimmed = command.trim();
    if trimmed.is_empty() {
        return Err(ApiError::BadRequest("`command` is empty; say what the robot should do".to_owned()));
    }
    let chars = trimmed.chars().count();
    if chars > MAX_COMMAND_CHARS {
        return Err(ApiError::BadRequest(format!(
            "`command` is {chars} characters long; the limit is {MAX_COMMAND_CHARS}"
        )));
    }
    if trimmed.chars().any(|c| c.is_control() && c != '\n' && c != '\t') {
        return Err(ApiError::BadRequest("`command` contains control characters".to_owned()));
    }
    Ok(trimmed)
}

/// A session id is what a client picks to keep its own conversation ("it", "there", an open
/// "which one?"): 1–64 letters, digits, `-`, `_` or `.`. Without one a command has no context.
pub(crate) fn check_session(session: Option<&str>) -> Result<Option<&str>, ApiError> {
    match session {
        None => Ok(None),
        Some(id)
            if (1..=64).contains(&id.len())
                && id.chars().all(|c| c.is_ascii_alphanumeric() || matches!(c, '-' | '_' | '.')) =>
        {
            Ok(Some(id))
        }
        Some(_) => Err(ApiError::BadRequest(
            "`session` must be 1–64 letters, digits, `-`, `_` or `.` (any id your client keeps)".to_owned(),
        )),
    }
}

pub(crate) fn parse_command(shared: &Shared, session: Option<&str>, command: &str) -> Result<Parsed, ApiError> {
    let command = check_command(command)?;
    let session = check_session(session)?;
    shared.parser.parse(session, command).map_err(ApiError::Clarification)
}

/// What a submitted command became: an answer (a question about the world) or a queued task.
pub(crate) enum Submitted {
    /// "what is in the red bin?" is answered, never queued.
    Answer(String),
    /// The stored task.
    Task(Box<Task>),
}

/// Parses and queues a typed (or spoken) command, as `POST /api/v1/tasks` with `command`.
pub(crate) async fn submit_command(
    shared: &Shared,
    session: Option<&str>,
    command: &str,
) -> Result<Submitted, ApiError> {
    if let Some(answer) = shared.parser.answer(check_command(command)?) {
        return Ok(Submitted::Answer(answer));
    }
    let parsed = parse_command(shared, session, command)?;
    // An answer to "which one?" ("the cube near n5") is stored as the whole command it
    // completes ("put the cube near n5 in the red bin"), so the task list reads true.
    let text = if parsed.answered_question { parsed.spec.to_string() } else { command.trim().to_owned() };
    queue(shared, &text, &parsed.spec).await.map(|t| Submitted::Task(Box::new(t)))
}

/// Stores a task and wakes the worker; committed before the answer, so an acknowledged task
/// survives a crash.
pub(crate) async fn queue(shared: &Shared, command: &str, spec: &TaskSpec) -> Result<Task, ApiError> {
    let spec = serde_json::to_value(spec).map_err(|e| ApiError::Internal(e.to_string()))?;
    let gate = shared.queue_gate.read().await;
    let task = shared.db.insert_task(command, Some(&spec), None).await?;
    shared.task_changed(&task);
    drop(gate);
    shared.wake_worker();
    Ok(task)
}
