//! The project's named colours: one palette for the 2-D simulator, the arm world, the renderers
//! and the language layer's colour words, plus `#rrggbb`.
//!
//! ```
//! use ferrobot_core::colour::{colour_by_name, parse};
//! assert_eq!(colour_by_name("Red"), parse("red"));
//! assert_eq!(parse("#ff8000"), Some([255, 128, 0]));
//! assert_eq!(parse("mauve"), None);
//! ```

/// Named colours a scenario may use, with the RGB they are drawn and seen in.
pub const COLOURS: [(&str, [u8; 3]); 12] = [
    ("red", [220, 40, 40]),
    ("green", [40, 170, 60]),
    ("blue", [40, 90, 220]),
    ("yellow", [240, 200, 0]),
    ("orange", [240, 130, 20]),
    ("purple", [150, 60, 190]),
    ("cyan", [20, 190, 200]),
    ("magenta", [220, 50, 170]),
    ("black", [20, 20, 20]),
    ("white", [250, 250, 250]),
    ("grey", [128, 128, 128]),
    ("brown", [140, 90, 40]),
];

/// The RGB of a named colour.
pub fn colour_by_name(name: &str) -> Option<[u8; 3]> {
    COLOURS.iter().find(|(n, _)| n.eq_ignore_ascii_case(name)).map(|(_, c)| *c)
}

/// A colour name of [`COLOURS`] or `#rrggbb`.
pub fn parse(text: &str) -> Option<[u8; 3]> {
    let text = text.trim();
    if let Some(hex) = text.strip_prefix('#') {
        if hex.len() != 6 || !hex.is_ascii() {
            return None;
        }
        let byte = |i: usize| u8::from_str_radix(&hex[i..i + 2], 16).ok();
        return Some([byte(0)?, byte(2)?, byte(4)?]);
    }
    colour_by_name(text)
}
