//! The crate's one error type.

/// Everything the renderer refuses. Every message names the field or item that is wrong.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum RenderError {
    /// An intrinsic parameter (`fx`, `fy`, `cx`, `cy`) is not finite, or a focal length is not positive.
    #[error("intrinsics: {field} must be {requirement}, got {value}")]
    BadIntrinsic {
        /// `fx`, `fy`, `cx` or `cy`.
        field: &'static str,
        /// "finite and positive" or "finite".
        requirement: &'static str,
        /// The value given.
        value: f64,
    },
    /// The image has a zero side, or more pixels than the renderer addresses.
    #[error("intrinsics: image size {width}×{height} must be between 1×1 and {max}×{max}")]
    BadImageSize {
        /// Width given, pixels.
        width: u32,
        /// Height given, pixels.
        height: u32,
        /// The largest side accepted.
        max: u32,
    },
    /// The clip distances are not `0 < near < far`, both finite.
    #[error("camera: clip distances must satisfy 0 < near < far (finite), got near {near} m, far {far} m")]
    BadClip {
        /// Near clip distance given, metres.
        near: f64,
        /// Far clip distance given, metres.
        far: f64,
    },
    /// A pose (of the camera or of a scene item) has a non-finite component.
    #[error("{what}: pose is not finite (translation {translation:?})")]
    NonFinitePose {
        /// Whose pose ("camera", "item 3").
        what: String,
        /// Its translation, for the message.
        translation: [f64; 3],
    },
    /// `Camera::look_at` was given an eye at the target, or an up vector along the view direction.
    #[error("look_at: {reason}")]
    BadLookAt {
        /// Why, in a sentence.
        reason: &'static str,
    },
    /// A triangle names a vertex that the mesh does not have.
    #[error("mesh: triangle {triangle} refers to vertex {index}, but the mesh has {vertices} vertices")]
    IndexOutOfRange {
        /// The triangle's index.
        triangle: usize,
        /// The vertex index it names.
        index: u32,
        /// How many vertices the mesh has.
        vertices: usize,
    },
    /// A vertex position, normal or texture coordinate is NaN or infinite.
    #[error("mesh: {what} {index} is not finite: {value:?}")]
    NonFiniteVertex {
        /// "position", "normal" or "uv".
        what: &'static str,
        /// The vertex index.
        index: usize,
        /// The components.
        value: Vec<f32>,
    },
    /// Per-vertex normals or UVs, or per-triangle face tags, do not pair up with the mesh.
    #[error("mesh: {what} has {got} entries, the mesh has {expected} {per}")]
    LengthMismatch {
        /// "normals", "uvs" or "face tags".
        what: &'static str,
        /// Entries given.
        got: usize,
        /// Entries needed.
        expected: usize,
        /// "vertices" or "triangles".
        per: &'static str,
    },
    /// A shape constructor got a size that is not finite and positive, or too few segments.
    #[error("{shape}: {field} must be {requirement}, got {value}")]
    BadShape {
        /// "cuboid", "cylinder", "sphere", "quad".
        shape: &'static str,
        /// The parameter.
        field: &'static str,
        /// What it must be.
        requirement: &'static str,
        /// The value given.
        value: f64,
    },
    /// A texture's pixel buffer does not have `3 · width · height` bytes, or a side is zero.
    #[error("texture: {width}×{height} RGB needs {expected} bytes and non-zero sides, got {got} bytes")]
    BadTexture {
        /// Width given.
        width: u32,
        /// Height given.
        height: u32,
        /// Bytes needed.
        expected: usize,
        /// Bytes given.
        got: usize,
    },
    /// A scene item names a mesh, texture or item that the scene does not hold.
    #[error("scene: {what} {index} does not exist (the scene has {count})")]
    UnknownHandle {
        /// "mesh", "texture" or "item".
        what: &'static str,
        /// The index named.
        index: usize,
        /// How many the scene holds.
        count: usize,
    },
    /// Object id 0 marks background pixels in the id image; items need another.
    #[error("scene: object id 0 is reserved for the background; give item ids from 1")]
    ReservedObjectId,
    /// A light or colour parameter is out of range.
    #[error("lighting: {field} must be {requirement}, got {value}")]
    BadLighting {
        /// The parameter.
        field: &'static str,
        /// What it must be.
        requirement: &'static str,
        /// The value given.
        value: f64,
    },
    /// Font bytes that are not a TrueType/OpenType font.
    #[error("font: {0}")]
    BadFont(String),
    /// The PNG encoder failed (it does not on an in-memory buffer; kept so no call panics).
    #[error("png: {0}")]
    Png(String),
}
