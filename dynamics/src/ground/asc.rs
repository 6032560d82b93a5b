//! The ESRI ASCII grid (.asc) reader: text in, [`GridData`] out, no file I/O (the caller
//! reads the file). Header lines `key value` (keys in any case): ncols, nrows, xllcorner
//! or xllcenter, yllcorner or yllcenter, cellsize, and optionally NODATA_value; then
//! nrows lines of ncols numbers, the north row first. Blank lines are skipped. Every
//! error names its line (1-based) and what is wrong.

use super::grid::{GridData, MAX_GRID_SAMPLES};
use super::GroundError;

fn err(line: usize, reason: impl Into<String>) -> GroundError {
    GroundError::Asc {
        line,
        reason: reason.into(),
    }
}

/// The header keys, in the order they are reported missing.
const KEYS: [&str; 6] = ["ncols", "nrows", "xll", "yll", "cellsize", "nodata_value"];

/// Parses an ESRI ASCII grid. Refuses a missing or repeated header key, sizes below 4 or
/// above [`MAX_GRID_SAMPLES`] samples, a cell size not positive, a value that is not a
/// finite number, a short or long row, and too few or too many rows.
pub fn parse_asc(text: &str) -> Result<GridData, GroundError> {
    let mut header: [Option<(f64, usize)>; 6] = [None; 6];
    let mut centred = [false; 2];
    let mut lines = text.lines().enumerate().map(|(i, l)| (i + 1, l)).peekable();
    // Header: lines whose first token is not a number.
    while let Some(&(n, line)) = lines.peek() {
        let mut tok = line.split_whitespace();
        let Some(key) = tok.next() else {
            lines.next();
            continue;
        };
        if key.parse::<f64>().is_ok() {
            break;
        }
        let k = key.to_ascii_lowercase();
        let slot = match k.as_str() {
            "ncols" => 0,
            "nrows" => 1,
            "xllcorner" | "xllcenter" => 2,
            "yllcorner" | "yllcenter" => 3,
            "cellsize" => 4,
            "nodata_value" => 5,
            _ => return Err(err(n, format!("unknown header key '{key}'"))),
        };
        if (2..4).contains(&slot) {
            centred[slot - 2] = k.ends_with("center");
        }
        let value = tok
            .next()
            .ok_or_else(|| err(n, format!("'{key}' has no value")))?;
        if tok.next().is_some() {
            return Err(err(n, format!("'{key}' has more than one value")));
        }
        let v: f64 = value
            .parse()
            .map_err(|_| err(n, format!("'{key}' value '{value}' is not a number")))?;
        if !v.is_finite() {
            return Err(err(n, format!("'{key}' value {value} is not finite")));
        }
        if header[slot].is_some() {
            return Err(err(n, format!("'{key}' given twice")));
        }
        header[slot] = Some((v, n));
        lines.next();
    }
    let data_line = lines.peek().map_or(text.lines().count() + 1, |&(n, _)| n);
    for (slot, name) in KEYS.iter().enumerate().take(5) {
        if header[slot].is_none() {
            let shown = match *name {
                "xll" => "xllcorner (or xllcenter)",
                "yll" => "yllcorner (or yllcenter)",
                s => s,
            };
            return Err(err(data_line, format!("the header lacks '{shown}'")));
        }
    }
    let count = |slot: usize| -> Result<usize, GroundError> {
        let (v, n) = header[slot].expect("checked above");
        if v.fract() != 0.0 || !(4.0..=MAX_GRID_SAMPLES as f64).contains(&v) {
            return Err(err(
                n,
                format!(
                    "{} = {v}: a whole number of at least 4 is needed",
                    KEYS[slot]
                ),
            ));
        }
        Ok(v as usize)
    };
    let (ncols, nrows) = (count(0)?, count(1)?);
    if ncols * nrows > MAX_GRID_SAMPLES {
        let n = header[1].expect("checked").1;
        return Err(err(
            n,
            format!("{ncols} × {nrows} samples is too large (at most {MAX_GRID_SAMPLES})"),
        ));
    }
    let (cellsize, cn) = header[4].expect("checked");
    if cellsize <= 0.0 {
        return Err(err(cn, format!("cellsize {cellsize} must be positive")));
    }
    let corner = |slot: usize| {
        let v = header[slot].expect("checked").0;
        if centred[slot - 2] {
            v - 0.5 * cellsize
        } else {
            v
        }
    };
    let mut values = Vec::with_capacity(ncols * nrows);
    let mut rows = 0;
    let mut last = data_line;
    for (n, line) in lines {
        if line.trim().is_empty() {
            continue;
        }
        last = n;
        if rows == nrows {
            return Err(err(n, format!("more data rows than nrows = {nrows}")));
        }
        let mut k = 0;
        for tok in line.split_whitespace() {
            k += 1;
            if k > ncols {
                return Err(err(
                    n,
                    format!("row {rows} has more than ncols = {ncols} values"),
                ));
            }
            let v: f64 = tok
                .parse()
                .map_err(|_| err(n, format!("value {k} '{tok}' is not a number")))?;
            if !v.is_finite() {
                return Err(err(n, format!("value {k} is {tok}, not a finite number")));
            }
            values.push(v);
        }
        if k < ncols {
            return Err(err(
                n,
                format!("row {rows} has {k} values, the header says ncols = {ncols}"),
            ));
        }
        rows += 1;
    }
    if rows < nrows {
        return Err(err(
            last,
            format!("{rows} data rows, the header says nrows = {nrows}"),
        ));
    }
    Ok(GridData {
        ncols,
        nrows,
        xllcorner: corner(2),
        yllcorner: corner(3),
        cellsize,
        nodata: header[5].map(|(v, _)| v),
        values,
    })
}
