//! One HTTP route, described once: its method and path, who may call it, and what the OpenAPI
//! document says of it. The API's table of these (in `api.rs`) builds the axum router, the
//! authentication rule and the document's `paths`, so no route can be served undocumented,
//! documented unserved, or guarded differently from what its description says.

use serde_json::Value;

/// The HTTP methods the API uses.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub(crate) enum Verb {
    /// A read (axum's `get` also answers `HEAD`).
    Get,
    /// A change.
    Post,
    /// A replacement of one resource.
    Put,
    /// A removal of one resource.
    Delete,
}

impl Verb {
    /// The method as an OpenAPI operation key: `get`, `post`.
    pub(crate) fn key(self) -> &'static str {
        match self {
            Verb::Get => "get",
            Verb::Post => "post",
            Verb::Put => "put",
            Verb::Delete => "delete",
        }
    }
}

/// Who may call a route.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Access {
    /// Anyone, always: the dashboard page, its assets, the probes and the API description,
    /// which show nothing of the robot or its history.
    Open,
    /// A read of the robot or its history: the token when reads need it (`ReadAccess::Token`).
    Read,
    /// A change: the token, always. Every POST, PUT and DELETE is one.
    Write,
}

/// One documented answer of a route. The answers every guarded route and every route with a
/// body share (401; 400, 413, 415) are added by the document from [`Access`] and
/// [`Route::body`], so a route lists only its own.
#[derive(Clone, Debug)]
pub(crate) enum Reply {
    /// A JSON body: what it is, and its schema.
    Json(&'static str, Value),
    /// A body of another media type (HTML, JavaScript, CSS, text), not described further.
    Media(&'static str, &'static str),
    /// The error envelope (`#/components/schemas/Error`), and what the status means here.
    Error(&'static str),
    /// No body (the WebSocket's `101`).
    Empty(&'static str),
}

impl Reply {
    /// `400`: the request (body, query or path) is malformed.
    pub(crate) const BAD_REQUEST: Reply = Reply::Error("malformed body, unknown field, empty or too long command");
    /// `401`.
    pub(crate) const UNAUTHORIZED: Reply = Reply::Error("missing or wrong bearer token");
    /// `413`.
    pub(crate) const TOO_LARGE: Reply = Reply::Error("body over the limit");
    /// `415`.
    pub(crate) const NOT_JSON: Reply =
        Reply::Error("the body was sent with a Content-Type other than application/json");
    /// `422`: the parser's question back.
    pub(crate) const CLARIFICATION: Reply =
        Reply::Error("the command was not understood: a question back, with suggestions");
    /// `404` of a route that names a task.
    pub(crate) const NO_SUCH_TASK: Reply = Reply::Error("no such task");
}

/// One route: what it answers, who may call it, how it is described, and its handler (`H`: an
/// axum `MethodRouter` in the API's table; the document never looks at it).
pub(crate) struct Route<H> {
    /// The method.
    pub(crate) verb: Verb,
    /// The path template (`/api/v1/tasks/{id}`), as axum and OpenAPI both write it.
    pub(crate) path: &'static str,
    /// Who may call it.
    pub(crate) access: Access,
    /// The OpenAPI `summary`.
    pub(crate) summary: &'static str,
    /// OpenAPI parameter objects (path and query).
    pub(crate) parameters: Vec<Value>,
    /// The schema of the JSON body it takes, if it takes one.
    pub(crate) body: Option<Value>,
    /// Its own documented answers, by status.
    pub(crate) replies: Vec<(u16, Reply)>,
    /// What serves it.
    pub(crate) handler: H,
}

impl<H> Route<H> {
    /// A route with no parameters, no body and no documented answers yet.
    pub(crate) fn new(verb: Verb, path: &'static str, access: Access, summary: &'static str, handler: H) -> Self {
        Route { verb, path, access, summary, parameters: Vec::new(), body: None, replies: Vec::new(), handler }
    }

    /// With these parameters.
    pub(crate) fn parameters(mut self, parameters: Vec<Value>) -> Self {
        self.parameters = parameters;
        self
    }

    /// Taking a JSON body of this schema.
    pub(crate) fn body(mut self, schema: Value) -> Self {
        self.body = Some(schema);
        self
    }

    /// With this answer documented.
    pub(crate) fn reply(mut self, status: u16, reply: Reply) -> Self {
        self.replies.push((status, reply));
        self
    }
}
