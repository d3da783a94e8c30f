//! TSPLIB reader for symmetric EUC_2D instances (the `tether tsp` and benchmark input).
//!
//! Accepts `KEY: value` and `KEY : value`, stops at `EOF` or at the end of the text, and
//! rejects anything else with the line it found it on.

use nalgebra::Point2;
use thiserror::Error;

/// The most nodes a TSPLIB file may declare: twice the largest scenario, the size up to which
/// `tether tsp --time-ms` keeps its budget, and what a `DIMENSION` typo must not turn into a
/// terabyte allocation.
pub const MAX_DIMENSION: usize = 200_000;

/// A parsed instance: cities in file order (node ids 1..=n become indices 0..n).
#[derive(Debug, Clone, PartialEq)]
pub struct TsplibInstance {
    pub name: String,
    pub points: Vec<Point2<f64>>,
}

#[derive(Debug, Error, PartialEq)]
pub enum TsplibError {
    #[error("line {line}: {message}")]
    Line { line: usize, message: String },
    #[error("{0}")]
    Whole(String),
}

fn at(line: usize, message: impl Into<String>) -> TsplibError {
    TsplibError::Line {
        line,
        message: message.into(),
    }
}

/// What the header lines have said so far.
#[derive(Default)]
struct Header {
    name: Option<String>,
    dimension: Option<usize>,
    euc_2d: bool,
}

impl Header {
    /// One `KEY: value` line.
    fn keyword(&mut self, line_no: usize, line: &str) -> Result<(), TsplibError> {
        let Some((key, value)) = line.split_once(':') else {
            return Err(at(
                line_no,
                format!("expected `KEY: value` or a section name, got {line:?}"),
            ));
        };
        let (key, value) = (key.trim(), value.trim());
        match key {
            "NAME" => self.name = Some(value.to_string()),
            "COMMENT" => {}
            "TYPE" if value == "TSP" => {}
            "TYPE" => {
                return Err(at(
                    line_no,
                    format!("TYPE {value:?} is not supported (only TSP)"),
                ));
            }
            "DIMENSION" => {
                let d: usize = value.parse().map_err(|_| {
                    at(
                        line_no,
                        format!("DIMENSION {value:?} is not a whole number"),
                    )
                })?;
                if d == 0 {
                    return Err(at(line_no, "DIMENSION must be at least 1"));
                }
                if d > MAX_DIMENSION {
                    return Err(at(
                        line_no,
                        format!("DIMENSION {d} is over the {MAX_DIMENSION} nodes tether solves"),
                    ));
                }
                self.dimension = Some(d);
            }
            "EDGE_WEIGHT_TYPE" if value == "EUC_2D" => self.euc_2d = true,
            "EDGE_WEIGHT_TYPE" => {
                return Err(at(
                    line_no,
                    format!("EDGE_WEIGHT_TYPE {value:?} is not supported (only EUC_2D)"),
                ));
            }
            other => return Err(at(line_no, format!("unknown keyword {other:?}"))),
        }
        Ok(())
    }
}

/// One `id x y` line of NODE_COORD_SECTION, stored into `coords` (ids 1..=coords.len()).
fn coordinate(
    line_no: usize,
    line: &str,
    coords: &mut [Option<Point2<f64>>],
) -> Result<(), TsplibError> {
    let dim = coords.len();
    let fields: Vec<&str> = line.split_whitespace().collect();
    if fields.len() != 3 {
        return Err(at(line_no, format!("expected `id x y`, got {line:?}")));
    }
    let id: usize = fields[0].parse().map_err(|_| {
        at(
            line_no,
            format!("node id {:?} is not a whole number", fields[0]),
        )
    })?;
    let number = |axis: &str, f: &str| {
        f.parse::<f64>()
            .map_err(|_| at(line_no, format!("{axis} coordinate {f:?} is not a number")))
    };
    let (x, y) = (number("x", fields[1])?, number("y", fields[2])?);
    if !(x.is_finite() && y.is_finite()) {
        return Err(at(line_no, "coordinates must be finite"));
    }
    if id == 0 || id > dim {
        return Err(at(line_no, format!("node id {id} outside 1..={dim}")));
    }
    if coords[id - 1].replace(Point2::new(x, y)).is_some() {
        return Err(at(line_no, format!("node id {id} appears twice")));
    }
    Ok(())
}

/// Parses the text of a `.tsp` file.
pub fn parse_tsplib(text: &str) -> Result<TsplibInstance, TsplibError> {
    let mut header = Header::default();
    let mut coords: Vec<Option<Point2<f64>>> = Vec::new();
    let mut in_coords = false;
    let mut coord_count = 0usize;
    for (i, raw) in text.lines().enumerate() {
        let line_no = i + 1;
        let line = raw.trim();
        if line.is_empty() {
            continue;
        }
        if line == "EOF" {
            break;
        }
        if in_coords {
            let first = line.split_whitespace().next().unwrap_or("");
            if first.parse::<f64>().is_ok() {
                coordinate(line_no, line, &mut coords)?;
                coord_count += 1;
                continue;
            }
            in_coords = false;
        }
        if line.trim_end_matches(':').trim_end() == "NODE_COORD_SECTION" {
            let Some(dim) = header.dimension else {
                return Err(at(line_no, "NODE_COORD_SECTION before DIMENSION"));
            };
            if !header.euc_2d {
                return Err(at(line_no, "NODE_COORD_SECTION before EDGE_WEIGHT_TYPE"));
            }
            coords = vec![None; dim];
            in_coords = true;
            continue;
        }
        header.keyword(line_no, line)?;
    }
    let dim = header
        .dimension
        .ok_or_else(|| TsplibError::Whole("no DIMENSION given".into()))?;
    if coords.is_empty() {
        return Err(TsplibError::Whole("no NODE_COORD_SECTION found".into()));
    }
    if coord_count != dim {
        let missing = coords.iter().position(Option::is_none).map_or(0, |i| i + 1);
        return Err(TsplibError::Whole(format!(
            "DIMENSION is {dim} but {coord_count} nodes were given (first missing id: {missing})"
        )));
    }
    Ok(TsplibInstance {
        name: header.name.unwrap_or_default(),
        points: coords
            .into_iter()
            .map(|c| c.expect("all present"))
            .collect(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    const SMALL: &str = "NAME : tiny\nCOMMENT : three\nTYPE: TSP\nDIMENSION: 3\nEDGE_WEIGHT_TYPE : EUC_2D\nNODE_COORD_SECTION\n1 0 0\n2 3 0\n3 3 4\nEOF\n";

    #[test]
    fn both_colon_styles_and_eof() {
        let inst = parse_tsplib(SMALL).unwrap();
        assert_eq!(inst.name, "tiny");
        assert_eq!(inst.points.len(), 3);
        assert_eq!(inst.points[2], Point2::new(3.0, 4.0));
    }

    #[test]
    fn end_of_text_without_eof() {
        let text = SMALL.replace("EOF\n", "");
        assert_eq!(parse_tsplib(&text).unwrap().points.len(), 3);
    }

    #[test]
    fn scientific_notation_coordinates() {
        let text = SMALL.replace("3 3 4", "3 3.0e0 4.5e+00");
        assert_eq!(
            parse_tsplib(&text).unwrap().points[2],
            Point2::new(3.0, 4.5)
        );
    }

    #[test]
    fn errors_name_the_line() {
        let cases = [
            (SMALL.replace("3 3 4", "3 3 four"), 9, "y coordinate"),
            (SMALL.replace("EUC_2D", "GEO"), 5, "EDGE_WEIGHT_TYPE"),
            (SMALL.replace("COMMENT : three", "BOGUS"), 2, "KEY: value"),
            (SMALL.replace("3 3 4", "7 3 4"), 9, "outside"),
            (SMALL.replace("3 3 4", "2 3 4"), 9, "twice"),
            (
                SMALL.replace("DIMENSION: 3", "DIMENSION: x"),
                4,
                "whole number",
            ),
            (SMALL.replace("TYPE: TSP", "TYPE: ATSP"), 3, "ATSP"),
        ];
        for (text, line, needle) in cases {
            match parse_tsplib(&text) {
                Err(TsplibError::Line { line: l, message }) => {
                    assert_eq!(l, line, "{message}");
                    assert!(message.contains(needle), "{message}");
                }
                other => panic!("expected a line error, got {other:?}"),
            }
        }
    }

    #[test]
    fn missing_nodes_are_reported() {
        let text = SMALL.replace("3 3 4\n", "");
        let err = parse_tsplib(&text).unwrap_err();
        assert!(err.to_string().contains("first missing id: 3"), "{err}");
        assert!(parse_tsplib("NAME: x\n").is_err());
    }
}
