//! MovingAI benchmark formats (Sturtevant 2012, movingai.com/benchmarks/formats.html):
//! `.map` grids and `.map.scen` scenario lists.

use crate::error::{CoreError, Result, shorten};
use crate::grid::{Cell, GridMap, MapFormat};
use serde::Serialize;
use std::path::{Path, PathBuf};

const LETTERS: &str = "MovingAI maps use . G S (passable), @ O T (blocked), W (water)";

/// The cell a MovingAI terrain letter stands for.
pub(crate) fn cell_for_letter(ch: char) -> Option<Cell> {
    Some(match ch {
        // `S` (swamp) is passable from regular terrain, so it shares the ground class.
        '.' | 'G' | 'S' => Cell::Free,
        '@' | 'O' | 'T' => Cell::Lethal,
        'W' => Cell::Water,
        _ => return None,
    })
}

/// Reads a MovingAI `.map` file.
pub fn read_map(path: impl AsRef<Path>) -> Result<GridMap> {
    let path = path.as_ref();
    let text = crate::read_text(path)?;
    parse_map(&text, path)
}

/// Parses the text of a MovingAI `.map` file; `path` is used in error messages only.
///
/// ```
/// let text = "type octile\nheight 2\nwidth 3\nmap\n..@\nT..\n";
/// let map = ferrobot_core::movingai::parse_map(text, "tiny.map".as_ref())?;
/// assert_eq!(map.traversable_count(), 4);
/// # Ok::<(), ferrobot_core::CoreError>(())
/// ```
pub fn parse_map(text: &str, path: &Path) -> Result<GridMap> {
    let mut lines = text.lines().map(|l| l.trim_end_matches('\r')).enumerate();
    let syntax = |line: usize, expected: &str, found: &str| CoreError::Syntax {
        path: path.to_path_buf(),
        line,
        expected: expected.to_string(),
        found: shorten(found),
    };
    let mut header = |expected_key: &'static str| -> Result<(usize, String)> {
        match lines.next() {
            None => Err(syntax(0, &format!("`{expected_key} …` header"), "end of file")),
            Some((n, line)) => {
                let mut parts = line.split_whitespace();
                if parts.next() != Some(expected_key) {
                    return Err(syntax(n + 1, &format!("`{expected_key} …`"), line));
                }
                Ok((n + 1, parts.collect::<Vec<_>>().join(" ")))
            }
        }
    };
    let (type_line, kind) = header("type")?;
    if kind != "octile" {
        return Err(syntax(type_line, "`type octile`", &format!("type {kind}")));
    }
    let parse_size = |(n, value): (usize, String), key: &str| -> Result<usize> {
        match value.parse::<usize>() {
            Ok(v) if v > 0 && v <= 1 << 16 => Ok(v),
            _ => Err(syntax(n, &format!("`{key} N` with 0 < N ≤ 65536"), &format!("{key} {value}"))),
        }
    };
    let height = parse_size(header("height")?, "height")?;
    let width = parse_size(header("width")?, "width")?;
    let (map_line, rest) = header("map")?;
    if !rest.is_empty() {
        return Err(syntax(map_line, "`map`", &format!("map {rest}")));
    }
    // Check the declared size before allocating: `height 65536` / `width 65536` passes the
    // per-side check but asked for 32 GiB of cells and aborted.
    let count = crate::grid::check_cells(width, height, path, map_line, "height × width")?;
    if count > text.len() {
        return Err(CoreError::Invalid {
            path: path.to_path_buf(),
            line: map_line,
            message: format!(
                "height × width {height}×{width} = {count} cells, but the file is only {} bytes",
                text.len()
            ),
        });
    }
    let mut cells = Vec::with_capacity(count);
    let mut letters = Vec::with_capacity(count);
    let mut last_line = map_line;
    for row in 0..height {
        let Some((n, line)) = lines.next() else {
            return Err(syntax(last_line + 1, &format!("row {} of {height} ({width} cells)", row + 1), "end of file"));
        };
        last_line = n + 1;
        let count = line.chars().count();
        if count != width {
            return Err(syntax(
                n + 1,
                &format!("row {} of {height} with {width} cells", row + 1),
                &format!("{count} cells: {line}"),
            ));
        }
        for (column, ch) in line.chars().enumerate() {
            let cell = cell_for_letter(ch).ok_or(CoreError::Terrain {
                path: path.to_path_buf(),
                line: n + 1,
                column: column + 1,
                ch,
                allowed: LETTERS,
            })?;
            cells.push(cell);
            letters.push(ch as u8);
        }
    }
    // Trailing blank lines are common in the wild; anything else means the header lied.
    if let Some((n, line)) = lines.find(|(_, l)| !l.trim().is_empty()) {
        return Err(syntax(n + 1, &format!("end of file after {height} rows"), line));
    }
    let mut map = GridMap::from_cells(width, height, cells)?;
    map.set_letters(letters, MapFormat::MovingAi);
    Ok(map)
}

/// Writes a map in MovingAI `.map` form (costs other than 1 and unknown cells have no MovingAI
/// letter: they become `.` and `@` respectively, as the format can't say more).
pub fn format_map(map: &GridMap) -> String {
    let mut out = format!("type octile\nheight {}\nwidth {}\nmap\n", map.height(), map.width());
    for y in 0..map.height() {
        for x in 0..map.width() {
            let letter = map.letter(map.index(x, y));
            out.push(match letter {
                b'.' | b'G' | b'S' | b'@' | b'O' | b'T' | b'W' => letter as char,
                _ => match map.cell(map.index(x, y)) {
                    Cell::Free | Cell::Cost(_) => '.',
                    Cell::Water => 'W',
                    Cell::Lethal | Cell::Unknown => '@',
                },
            });
        }
        out.push('\n');
    }
    out
}

/// Writes a map to a MovingAI `.map` file.
pub fn write_map(map: &GridMap, path: impl AsRef<Path>) -> Result<()> {
    let path = path.as_ref();
    std::fs::write(path, format_map(map)).map_err(|source| CoreError::Io { path: path.to_path_buf(), reason: source })
}

/// One shortest-path query from a `.map.scen` file.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Scenario {
    /// Difficulty bucket (usually ⌊optimal / 4⌋).
    pub bucket: u32,
    /// The map file named in the scenario.
    pub map: String,
    /// Map width the scenario was made for (cells).
    pub map_width: usize,
    /// Map height the scenario was made for (cells).
    pub map_height: usize,
    /// Start cell (column, row).
    pub start: (usize, usize),
    /// Goal cell (column, row).
    pub goal: (usize, usize),
    /// Optimal 8-connected length without corner cutting (cells).
    pub optimal_length: f64,
    /// How far a length may differ and still count as optimal: 1e-4, or one unit of the
    /// last digit written when the file is coarser (old files write 2 decimals).
    pub tolerance: f64,
    /// 1-based line in the file, for error messages.
    pub line: usize,
}

/// A parsed `.map.scen` file.
#[derive(Clone, Debug, PartialEq)]
pub struct ScenarioFile {
    /// The file read.
    pub path: PathBuf,
    /// Format version: 0 (no header, no size columns), 1 (tab separated) or 1.0 (old, spaces).
    pub version: String,
    /// The queries in file order.
    pub scenarios: Vec<Scenario>,
}

/// Reads a MovingAI `.map.scen` file: `version 1` (tab separated), the old space-separated
/// `version 1.0`, and header-less version 0 files (no width/height columns).
pub fn read_scenarios(path: impl AsRef<Path>) -> Result<ScenarioFile> {
    let path = path.as_ref();
    let text = crate::read_text(path)?;
    parse_scenarios(&text, path)
}

/// Parses the text of a `.map.scen` file; `path` is used in error messages only.
pub fn parse_scenarios(text: &str, path: &Path) -> Result<ScenarioFile> {
    let mut scenarios = Vec::new();
    let mut version = String::from("0");
    for (n, raw) in text.lines().enumerate() {
        let line_number = n + 1;
        let line = raw.trim_end_matches('\r');
        if line.trim().is_empty() {
            continue;
        }
        if n == 0 && line.starts_with("version") {
            let v = line["version".len()..].trim();
            if v != "1" && v != "1.0" {
                return Err(CoreError::Syntax {
                    path: path.to_path_buf(),
                    line: 1,
                    expected: "`version 1` or `version 1.0`".into(),
                    found: shorten(line),
                });
            }
            version = v.to_string();
            continue;
        }
        let fields: Vec<&str> =
            if line.contains('\t') { line.split('\t').collect() } else { line.split_whitespace().collect() };
        let expected_fields = if version == "0" { 7 } else { 9 };
        if fields.len() != expected_fields {
            return Err(CoreError::Syntax {
                path: path.to_path_buf(),
                line: line_number,
                expected: if expected_fields == 9 {
                    "9 fields: bucket map width height start_x start_y goal_x goal_y optimal".into()
                } else {
                    "7 fields: bucket map start_x start_y goal_x goal_y optimal".into()
                },
                found: format!("{} fields: {}", fields.len(), shorten(line)),
            });
        }
        let number = |index: usize, name: &str| -> Result<usize> {
            fields[index].trim().parse::<usize>().map_err(|_| CoreError::Syntax {
                path: path.to_path_buf(),
                line: line_number,
                expected: format!("a non-negative integer for {name} (field {})", index + 1),
                found: shorten(fields[index]),
            })
        };
        let offset = if version == "0" { 0 } else { 2 };
        let bucket = number(0, "bucket")? as u32;
        let (map_width, map_height) =
            if version == "0" { (0, 0) } else { (number(2, "map width")?, number(3, "map height")?) };
        let start = (number(2 + offset, "start x")?, number(3 + offset, "start y")?);
        let goal = (number(4 + offset, "goal x")?, number(5 + offset, "goal y")?);
        let optimal_text = fields[6 + offset].trim();
        let optimal_length = match optimal_text.parse::<f64>() {
            Ok(v) if v.is_finite() && v >= 0.0 => v,
            _ => {
                return Err(CoreError::Syntax {
                    path: path.to_path_buf(),
                    line: line_number,
                    expected: "a non-negative optimal length (field 9)".into(),
                    found: shorten(optimal_text),
                });
            }
        };
        let decimals = optimal_text.split_once('.').map_or(0, |(_, frac)| frac.len()) as i32;
        // One unit of the last written digit: HOG2-generated files truncate to six significant
        // digits (arena2 writes 229.764 for 229.76450…), so half a unit would be too strict.
        let tolerance = 10f64.powi(-decimals).max(1e-4);
        scenarios.push(Scenario {
            bucket,
            map: fields[1].trim().to_string(),
            map_width,
            map_height,
            start,
            goal,
            optimal_length,
            tolerance,
            line: line_number,
        });
    }
    Ok(ScenarioFile { path: path.to_path_buf(), version, scenarios })
}

impl ScenarioFile {
    /// Checks every scenario against `map`: sizes agree, start and goal are inside and traversable.
    /// The error names the scenario's line and what is wrong.
    pub fn validate(&self, map: &GridMap) -> Result<()> {
        for s in &self.scenarios {
            let invalid = |message: String| CoreError::Invalid { path: self.path.clone(), line: s.line, message };
            if self.version != "0" && (s.map_width != map.width() || s.map_height != map.height()) {
                return Err(invalid(format!(
                    "scenario is for a {}×{} map but the map is {}×{}",
                    s.map_width,
                    s.map_height,
                    map.width(),
                    map.height()
                )));
            }
            for (what, (x, y)) in [("start", s.start), ("goal", s.goal)] {
                match map.get(x, y) {
                    None => {
                        return Err(invalid(format!(
                            "{what} ({x}, {y}) is outside the {}×{} map",
                            map.width(),
                            map.height()
                        )));
                    }
                    Some(cell) if !cell.is_traversable() => {
                        return Err(invalid(format!(
                            "{what} ({x}, {y}) is on a blocked cell `{}`",
                            map.letter(map.index(x, y)) as char
                        )));
                    }
                    Some(_) => {}
                }
            }
        }
        Ok(())
    }
}

/// Writes scenarios in the current tab-separated `version 1` layout.
pub fn format_scenarios(scenarios: &[Scenario]) -> String {
    let mut out = String::from("version 1\n");
    for s in scenarios {
        out.push_str(&format!(
            "{}\t{}\t{}\t{}\t{}\t{}\t{}\t{}\t{:.8}\n",
            s.bucket, s.map, s.map_width, s.map_height, s.start.0, s.start.1, s.goal.0, s.goal.1, s.optimal_length
        ));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str) -> Result<GridMap> {
        parse_map(text, Path::new("t.map"))
    }

    #[test]
    fn truncated_map_says_which_row_is_missing() {
        let err = parse("type octile\nheight 3\nwidth 2\nmap\n..\n..\n").unwrap_err();
        assert_eq!(err.to_string(), "t.map:7: expected row 3 of 3 (2 cells), found `end of file`");
    }

    #[test]
    fn unknown_letter_names_line_and_column() {
        let err = parse("type octile\nheight 1\nwidth 3\nmap\n.x.\n").unwrap_err();
        assert_eq!(
            err.to_string(),
            "t.map:5:2: unknown terrain `x` (MovingAI maps use . G S (passable), @ O T (blocked), W (water))"
        );
    }

    #[test]
    fn wrong_row_width_is_reported() {
        let err = parse("type octile\nheight 1\nwidth 3\nmap\n....\n").unwrap_err();
        assert_eq!(err.to_string(), "t.map:5: expected row 1 of 1 with 3 cells, found `4 cells: ....`");
    }

    #[test]
    fn bad_header_is_reported() {
        let err = parse("type octile\nheigth 1\n").unwrap_err();
        assert_eq!(err.to_string(), "t.map:2: expected `height …`, found `heigth 1`");
        let err = parse("").unwrap_err();
        assert_eq!(err.to_string(), "t.map:0: expected `type …` header, found `end of file`");
    }

    #[test]
    fn all_terrain_letters_have_their_meaning() {
        let map = parse("type octile\nheight 1\nwidth 7\nmap\n.G@OTSW\n").unwrap();
        let cells: Vec<Cell> = map.cells().to_vec();
        use Cell::*;
        assert_eq!(cells, vec![Free, Free, Lethal, Lethal, Lethal, Free, Water]);
        assert_eq!(format_map(&map), "type octile\nheight 1\nwidth 7\nmap\n.G@OTSW\n");
    }

    #[test]
    fn both_scenario_layouts_parse() {
        let new = "version 1\n0\tmaps/a.map\t3\t2\t0\t0\t2\t1\t2.41421356\n";
        let old = "version 1.0\n0 maps/a.map 3 2 0 0 2 1 2.41\n";
        let a = parse_scenarios(new, Path::new("a.scen")).unwrap();
        let b = parse_scenarios(old, Path::new("b.scen")).unwrap();
        assert_eq!(a.scenarios[0].start, b.scenarios[0].start);
        assert_eq!(a.scenarios[0].tolerance, 1e-4);
        assert!((b.scenarios[0].tolerance - 0.01).abs() < 1e-12);
        let v0 = parse_scenarios("0 a.map 0 0 2 1 2.4142\n", Path::new("c.scen")).unwrap();
        assert_eq!(v0.version, "0");
        assert_eq!(v0.scenarios[0].goal, (2, 1));
    }

    #[test]
    fn start_on_a_wall_is_rejected_with_its_line() {
        let map = parse("type octile\nheight 1\nwidth 3\nmap\n.@.\n").unwrap();
        let scen = parse_scenarios("version 1\n0\ta.map\t3\t1\t1\t0\t2\t0\t1\n", Path::new("a.scen")).unwrap();
        assert_eq!(scen.validate(&map).unwrap_err().to_string(), "a.scen:2: start (1, 0) is on a blocked cell `@`");
    }
}
