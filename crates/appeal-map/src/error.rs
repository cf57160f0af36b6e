//! The errors of reading and writing map, fixture and goal files.
//!
//! Every variant names the file (or, for an ASCII fixture, the name the caller gave it), the key
//! or line where the problem is, what was expected, and — where there is one — the fix. The CLI
//! prints them as they are and exits with status 2, so the text is written for the person who
//! has to edit the file.

use std::fmt;
use std::path::PathBuf;

use crate::Occupancy;

/// What went wrong with a map, fixture or goals file.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum MapError {
    /// The file could not be read (missing, a directory, no permission, not UTF-8, …).
    #[error("{}: cannot read the file: {source}; check the path and its permissions", path.display())]
    Read {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },

    /// A file could not be written.
    #[error("{}: cannot write the file: {source}", path.display())]
    Write {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },

    /// Saving would replace an existing file and overwriting was not asked for.
    #[error(
        "{}: the file already exists; choose another name or allow overwriting (SaveOptions::overwrite, `--force` on the command line)",
        path.display()
    )]
    AlreadyExists { path: PathBuf },

    /// The text is not YAML, or does not have the structure the file type needs.
    #[error("{}{}: not a valid {what}: {message}", path.display(), At(*line, *column))]
    Yaml {
        path: PathBuf,
        /// What the file should have been, e.g. "map_server YAML file".
        what: &'static str,
        line: Option<usize>,
        column: Option<usize>,
        message: String,
    },

    /// A required key is absent.
    #[error("{}: the key `{key}` is missing; add a line `{key}: …` with {expected}", path.display())]
    MissingKey {
        path: PathBuf,
        key: &'static str,
        expected: &'static str,
    },

    /// A key the file type does not know (usually a typo).
    #[error(
        "{}{}: unknown key `{key}`{}; the keys are {known}",
        path.display(), At(*line, None), DidYouMean(*suggestion)
    )]
    UnknownKey {
        path: PathBuf,
        key: String,
        line: Option<usize>,
        known: &'static str,
        suggestion: Option<&'static str>,
    },

    /// A key's value is of the wrong kind or out of its range.
    #[error(
        "{}{}: `{key}` must be {expected}, found {found}{}",
        path.display(), At(*line, None), Hint(hint)
    )]
    BadValue {
        path: PathBuf,
        key: &'static str,
        line: Option<usize>,
        expected: &'static str,
        found: String,
        hint: Option<String>,
    },

    /// `free_thresh` is not below `occupied_thresh`.
    #[error(
        "{}: free_thresh ({free}) must be smaller than occupied_thresh ({occupied}); map_server's usual values are free_thresh 0.196, occupied_thresh 0.65",
        path.display()
    )]
    ThresholdOrder {
        path: PathBuf,
        free: f64,
        occupied: f64,
    },

    /// The image named by the YAML file is not there or cannot be read.
    #[error(
        "{}: cannot read the image {} named by its `image` key: {source}; the path is relative to the YAML file's folder unless it is absolute",
        yaml.display(), image.display()
    )]
    ImageMissing {
        yaml: PathBuf,
        image: PathBuf,
        #[source]
        source: std::io::Error,
    },

    /// The image's first bytes are not those of a supported format.
    #[error(
        "{}: {found} is not a supported image; expected {expected}; convert it, e.g. `convert in.xyz -colorspace gray out.pgm`",
        path.display()
    )]
    BadMagic {
        path: PathBuf,
        found: String,
        expected: &'static str,
    },

    /// A malformed field in a PGM/PPM header.
    #[error("{}: line {line}: header field {field} must be {expected}, found {found}", path.display())]
    BadHeader {
        path: PathBuf,
        line: usize,
        field: &'static str,
        expected: &'static str,
        found: String,
    },

    /// A pixel sample that is not a number or exceeds the header's maxval.
    #[error("{}: {location}: sample {found} is not {expected}", path.display())]
    BadSample {
        path: PathBuf,
        /// "line 7" for ASCII images, "byte 1234" for binary ones.
        location: String,
        found: String,
        expected: String,
    },

    /// The image ends before `width × height` pixels.
    #[error(
        "{}: the image is truncated: the header says {width}x{height}, which needs {expected} {unit}, but the file has {found}; the file was cut short or the header is wrong",
        path.display()
    )]
    ImageTruncated {
        path: PathBuf,
        width: usize,
        height: usize,
        expected: usize,
        found: usize,
        unit: &'static str,
    },

    /// The image has clearly more data than the header's size says.
    #[error(
        "{}: the header says {width}x{height} ({expected} {unit}) but the file holds {found}; fix the width/height line of the header",
        path.display()
    )]
    ImageSizeMismatch {
        path: PathBuf,
        width: usize,
        height: usize,
        expected: usize,
        found: usize,
        unit: &'static str,
    },

    /// The decoder of a compressed format (PNG) rejected the data.
    #[error("{}: cannot decode the {format} image: {message}", path.display())]
    ImageDecode {
        path: PathBuf,
        format: &'static str,
        message: String,
    },

    /// The image header declares more cells than the reader accepts (checked before allocating).
    #[error(
        "{}: the map is {width}x{height} = {cells} cells, more than the limit of {limit}; raise LoadOptions::max_cells if the machine has the memory, or crop/downsample the image",
        path.display(), cells = *width as u128 * *height as u128
    )]
    TooLarge {
        path: PathBuf,
        width: usize,
        height: usize,
        limit: u64,
    },

    /// An image with no pixels.
    #[error("{}: the image is {width}x{height}; a map needs at least one cell", path.display())]
    EmptyImage {
        path: PathBuf,
        width: usize,
        height: usize,
    },

    /// `save_map` was asked for an image format it cannot write.
    #[error(
        "{}: cannot write a map image with extension {extension:?}; use .pgm (map_saver's default) or .png",
        path.display()
    )]
    UnsupportedImageFormat { path: PathBuf, extension: String },

    /// A grid that cannot be written as a map_server map (e.g. a non-finite origin).
    #[error("{}: cannot save the map: {reason}", path.display())]
    Unsavable { path: PathBuf, reason: String },

    /// The header line of an ASCII map fixture is missing or malformed.
    #[error(
        "{name}: line {line}: {problem}; the first line must be `resolution R` or `resolution R origin X Y YAW`, e.g. `resolution 0.1`"
    )]
    AsciiHeader {
        name: String,
        line: usize,
        problem: String,
    },

    /// A character in an ASCII map row that is not a cell.
    #[error(
        "{name}: line {line}, column {column}: {found:?} is not a cell; use `#` occupied, `.` free, `?` unknown or a letter A–Z/a–z for a named free point"
    )]
    AsciiCell {
        name: String,
        line: usize,
        column: usize,
        found: char,
    },

    /// ASCII map rows of different lengths.
    #[error(
        "{name}: line {line}: the row has {found} cells but the first row (line {first_line}) has {expected}; every row must have the same width"
    )]
    AsciiRaggedRow {
        name: String,
        line: usize,
        first_line: usize,
        expected: usize,
        found: usize,
    },

    /// An ASCII map with a header but no rows.
    #[error("{name}: the map has no rows; add rows of `#`, `.`, `?` after the header line")]
    AsciiEmpty { name: String },

    /// The same point letter used twice in an ASCII map.
    #[error(
        "{name}: line {line}, column {column}: point {letter:?} was already placed at line {first_line}, column {first_column}; each letter names one point"
    )]
    AsciiDuplicatePoint {
        name: String,
        letter: char,
        line: usize,
        column: usize,
        first_line: usize,
        first_column: usize,
    },

    /// A point that [`crate::write_ascii_map`] cannot place.
    #[error("{name}: cannot write point {point:?}: {reason}")]
    AsciiPoint {
        name: String,
        point: String,
        reason: String,
    },

    /// A goal with a position that is not a finite number.
    #[error("goal {name:?}: position ({x}, {y}) is not finite")]
    GoalNotFinite { name: String, x: f64, y: f64 },

    /// A goal with an empty name.
    #[error("goal #{index}: the name is empty; give every goal a name")]
    GoalUnnamed { index: usize },

    /// Two goals with the same name.
    #[error(
        "goal {name:?}: the name is used by goals #{first} and #{second}; names must be unique"
    )]
    GoalDuplicate {
        name: String,
        first: usize,
        second: usize,
    },

    /// A goal outside the map.
    #[error(
        "goal {name:?}: ({x}, {y}) is off the map, which spans x {min_x}..{max_x}, y {min_y}..{max_y} (metres, map frame)"
    )]
    GoalOffMap {
        name: String,
        x: f64,
        y: f64,
        min_x: f64,
        max_x: f64,
        min_y: f64,
        max_y: f64,
    },

    /// A goal on a cell that is not free.
    #[error(
        "goal {name:?}: ({x}, {y}) lies on cell ({cx}, {cy}), which is {found:?}, not free space"
    )]
    GoalNotFree {
        name: String,
        x: f64,
        y: f64,
        cx: usize,
        cy: usize,
        found: Occupancy,
    },

    /// A goal closer to an obstacle than the robot's radius.
    #[error(
        "goal {name:?}: ({x}, {y}) is {clearance:.3} m from the nearest obstacle, less than the robot radius {radius} m; move it away from the wall"
    )]
    GoalTooClose {
        name: String,
        x: f64,
        y: f64,
        clearance: f64,
        radius: f64,
    },

    /// A goal closer to the map's edge than the robot's radius: the map ends there, and beyond it
    /// the robot would be off the map.
    #[error(
        "goal {name:?}: ({x}, {y}) is {edge:.3} m from the map's edge, less than the robot radius {radius} m; the goal is too close to the map's edge (nothing is known beyond it): move it inward"
    )]
    GoalNearEdge {
        name: String,
        x: f64,
        y: f64,
        edge: f64,
        radius: f64,
    },

    /// A goal that the robot cannot reach from the others.
    #[error(
        "goal {name:?}: ({x}, {y}) cannot be reached from goal {from:?} by a robot of radius {radius} m: no path through cells with that clearance (moving as the planner does, 8-connected without cutting corners) joins them; move the goal, or widen the passage in the map"
    )]
    GoalUnreachable {
        name: String,
        x: f64,
        y: f64,
        from: String,
        radius: f64,
    },

    /// A goal from which the laser would see too little of the map to localize by.
    #[error(
        "goal {name:?}: from ({x}, {y}) a laser of {range} m range meets mapped structure in only {share_pct:.0} % of directions (at least {need_pct:.0} % are needed): the robot cannot localize there and would drift; the free space around it may be the outside of the building read as free (check the map's free_thresh), so move the goal nearer walls"
    )]
    GoalUnseen {
        name: String,
        x: f64,
        y: f64,
        range: f64,
        share_pct: f64,
        need_pct: f64,
    },

    /// Goal generation asked for no goals.
    #[error("goal generation: the count is 0; ask for at least one goal (`--count N`)")]
    SpreadCount,

    /// A goal-generation distance that is negative or not a number.
    #[error("goal generation: {field} is {value} m; it must be a finite number of metres ≥ 0")]
    SpreadParam { field: &'static str, value: f64 },

    /// No free cell has room for the robot.
    #[error(
        "goal generation: no free cell has the robot radius {radius} m of clearance (to occupied and unknown cells and the map's edge); the widest place on the map is {widest:.3} m, so the robot fits nowhere — check the map (its thresholds, its free space) or the radius"
    )]
    SpreadNoRoom { radius: f64, widest: f64 },

    /// No cell of the robot's region has the asked-for clearance.
    #[error(
        "goal generation: no free cell has {clearance} m clearance in the largest region the robot can roam ({region_m2:.1} m²); the widest place there is {widest:.3} m — pass a smaller clearance (`--clearance {}` or less)",
        floor_cm(*widest)
    )]
    SpreadNoCandidate {
        clearance: f64,
        widest: f64,
        region_m2: f64,
    },

    /// No cell with the asked-for clearance sees enough of the map for the robot to localize.
    #[error(
        "goal generation: of the {candidates} cells with {clearance} m clearance in the largest region the robot can roam, none sees mapped structure within the laser's {range} m in {need_pct:.0} % of directions (the best sees {best_pct:.0} %): the robot could not localize at any goal; is the free space the outside of the building read as free (check the map's free_thresh)?"
    )]
    SpreadNoView {
        candidates: usize,
        clearance: f64,
        range: f64,
        need_pct: f64,
        best_pct: f64,
    },

    /// A laser range or view share for goal generation out of its range.
    #[error("goal generation: {field} is {value}; it must be {expected}")]
    SpreadView {
        field: &'static str,
        value: f64,
        expected: &'static str,
    },

    /// Fewer cells with the asked-for clearance than goals asked for.
    #[error(
        "goal generation: {count} goals asked for, but only {available} cells have {clearance} m clearance in the largest region the robot can roam; ask for at most {available} goals or pass a smaller clearance"
    )]
    SpreadTooFew {
        count: usize,
        available: usize,
        clearance: f64,
    },

    /// A map-variant parameter out of its range.
    #[error("map variant, {operation}: {field} is {value}; it must be {expected}")]
    VariantParam {
        operation: &'static str,
        field: &'static str,
        value: f64,
        expected: &'static str,
    },

    /// A map variant that would have more cells than a map may have.
    #[error(
        "map variant, {operation}: the new grid would be {width:.0}x{height:.0} cells, more than the limit of {limit}; ask for a coarser resolution"
    )]
    VariantTooLarge {
        operation: &'static str,
        width: f64,
        height: f64,
        limit: u64,
    },

    /// Spikes asked for on a map with no open space to start one from.
    #[error(
        "map variant, spikes: no free cell is {clearance} m from occupied and unknown cells and the map's edge, so no spike has a place to start; ask for 0 spikes or use a map with open space"
    )]
    SpikeNoStart { clearance: f64 },

    /// A robot radius that is negative or not a number.
    #[error("the robot radius {radius} m must be a finite number ≥ 0")]
    GoalRadius { radius: f64 },

    /// A distance field computed for a different grid than the one validated against.
    #[error(
        "the distance field is for a {field_width}x{field_height} grid but the map is {map_width}x{map_height}; compute it from the same map"
    )]
    FieldMismatch {
        field_width: usize,
        field_height: usize,
        map_width: usize,
        map_height: usize,
    },
}

/// Metres rounded down to the centimetre: a clearance the user can pass and still be satisfied.
fn floor_cm(m: f64) -> f64 {
    (m * 100.0).floor() / 100.0
}

/// " (line L, column C)" where known.
struct At(Option<usize>, Option<usize>);

impl fmt::Display for At {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match (self.0, self.1) {
            (Some(l), Some(c)) => write!(f, ": line {l}, column {c}"),
            (Some(l), None) => write!(f, ": line {l}"),
            _ => Ok(()),
        }
    }
}

struct DidYouMean(Option<&'static str>);

impl fmt::Display for DidYouMean {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.0 {
            Some(s) => write!(f, " (did you mean `{s}`?)"),
            None => Ok(()),
        }
    }
}

struct Hint<'a>(&'a Option<String>);

impl fmt::Display for Hint<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.0 {
            Some(h) => write!(f, "; {h}"),
            None => Ok(()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn messages_name_file_line_and_fix() {
        let e = MapError::UnknownKey {
            path: "maps/a.yaml".into(),
            key: "resolutoin".into(),
            line: Some(3),
            known: "image, resolution",
            suggestion: Some("resolution"),
        };
        let s = e.to_string();
        assert!(
            s.starts_with("maps/a.yaml: line 3: unknown key `resolutoin`"),
            "{s}"
        );
        assert!(s.contains("did you mean `resolution`?"), "{s}");

        let e = MapError::TooLarge {
            path: "big.pgm".into(),
            width: 100_000,
            height: 100_000,
            limit: 400_000_000,
        };
        assert!(e.to_string().contains("10000000000 cells"), "{e}");
    }
}
