//! Output helpers of `status`, `query` and `export`: aligned text tables, CSV fields and
//! numbers for people, CSV and JSON.

use serde_json::Value;

/// A text table: a header row and rows of cells, each column left- or right-aligned.
pub struct Table {
    header: Vec<String>,
    right: Vec<bool>,
    /// `None` is a blank line between groups of rows.
    rows: Vec<Option<Vec<String>>>,
}

impl Table {
    /// A table with these column names; `right[i]` right-aligns column `i` (numbers).
    pub fn new(header: Vec<String>, right: Vec<bool>) -> Table {
        Table {
            header,
            right,
            rows: Vec::new(),
        }
    }

    /// Adds a row (as many cells as columns).
    pub fn push(&mut self, row: Vec<String>) {
        self.rows.push(Some(row));
    }

    /// Adds a blank line.
    pub fn push_gap(&mut self) {
        self.rows.push(None);
    }

    /// The table as lines, columns two spaces apart, without trailing blanks.
    pub fn render(&self) -> String {
        let rows = || std::iter::once(&self.header).chain(self.rows.iter().flatten());
        let width = |i: usize| {
            rows()
                .map(|r| r.get(i).map_or(0, |c| c.chars().count()))
                .max()
                .unwrap_or(0)
        };
        let widths: Vec<usize> = (0..self.header.len()).map(width).collect();
        let mut out = String::new();
        let lines = std::iter::once(Some(&self.header)).chain(self.rows.iter().map(Option::as_ref));
        for row in lines {
            let Some(row) = row else {
                out.push('\n');
                continue;
            };
            let mut line = String::new();
            for (i, cell) in row.iter().enumerate() {
                if i > 0 {
                    line.push_str("  ");
                }
                let pad = widths[i].saturating_sub(cell.chars().count());
                if self.right.get(i).copied().unwrap_or(false) {
                    line.push_str(&" ".repeat(pad));
                    line.push_str(cell);
                } else {
                    line.push_str(cell);
                    line.push_str(&" ".repeat(pad));
                }
            }
            out.push_str(line.trim_end());
            out.push('\n');
        }
        out
    }
}

/// A number for people, with `digits` significant digits: `0.12346`, `262.51`, `1.2346e-5`.
pub fn fmt_sig(x: f64, digits: usize) -> String {
    if x.is_nan() {
        return "nan".to_string();
    }
    if x.is_infinite() {
        return if x > 0.0 { "inf" } else { "-inf" }.to_string();
    }
    if x == 0.0 {
        return "0".to_string();
    }
    // The magnitude after rounding to `digits`: 0.0999999 is 0.100, not 0.1000.
    let digits = digits.max(1);
    let rounded: f64 = format!("{:.*e}", digits - 1, x).parse().unwrap_or(x);
    let magnitude = rounded.abs().log10().floor() as i32;
    if !(-3..6).contains(&magnitude) {
        return format!("{:.*e}", digits.saturating_sub(1), x);
    }
    let decimals = (digits as i32 - 1 - magnitude).max(0) as usize;
    format!("{x:.decimals$}")
}

/// A float for CSV: shortest round-trip form, `inf`, `nan` (all read by pandas).
pub fn csv_num(x: f64) -> String {
    if x.is_nan() {
        "nan".to_string()
    } else if x.is_infinite() {
        if x > 0.0 { "inf" } else { "-inf" }.to_string()
    } else {
        format!("{x}")
    }
}

/// A float for JSON: a number, `"inf"` for infinity (as in scenes), `null` for NaN.
pub fn json_num(x: f64) -> Value {
    if x.is_nan() {
        Value::Null
    } else if x.is_infinite() {
        Value::String(if x > 0.0 { "inf" } else { "-inf" }.to_string())
    } else {
        serde_json::json!(x)
    }
}

/// One CSV field, quoted when it holds a comma, a quote or a line break (RFC 4180).
pub fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

/// One CSV line of fields.
pub fn csv_line<S: AsRef<str>>(fields: &[S]) -> String {
    let cells: Vec<String> = fields.iter().map(|f| csv_field(f.as_ref())).collect();
    cells.join(",")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tables_align_their_columns() {
        let mut t = Table::new(vec!["mu".into(), "lambda".into()], vec![false, true]);
        t.push(vec!["0.1".into(), "0.25".into()]);
        t.push_gap();
        t.push(vec!["inf".into(), "0.125".into()]);
        assert_eq!(t.render(), "mu   lambda\n0.1    0.25\n\ninf   0.125\n");
    }

    #[test]
    fn numbers_keep_their_significant_digits() {
        assert_eq!(fmt_sig(0.123456, 4), "0.1235");
        assert_eq!(fmt_sig(262.5125, 5), "262.51");
        assert_eq!(fmt_sig(1.2e-5, 3), "1.20e-5");
        assert_eq!(fmt_sig(f64::NAN, 3), "nan");
        assert_eq!(fmt_sig(f64::INFINITY, 3), "inf");
        assert_eq!(fmt_sig(0.0, 3), "0");
        // Digits that round up into the next power of ten (an axis tick at 0.1 comes out of
        // the arithmetic as 0.09999999999999998).
        assert_eq!(fmt_sig(0.1 - 2e-17, 3), "0.100");
        assert_eq!(fmt_sig(-0.1 + 2e-17, 3), "-0.100");
        assert_eq!(fmt_sig(99.996, 4), "100.0");
        assert_eq!(fmt_sig(999_999.7, 3), "1.00e6");
        assert_eq!(fmt_sig(0.000_999_97, 3), "0.00100");
        assert_eq!(fmt_sig(0.000_099_997, 3), "1.00e-4");
        assert_eq!(csv_num(0.1), "0.1");
        assert_eq!(json_num(f64::NAN), Value::Null);
        assert_eq!(json_num(f64::INFINITY), Value::String("inf".into()));
    }

    #[test]
    fn csv_fields_are_quoted_when_needed() {
        assert_eq!(
            csv_line(&["a", "b,c", "say \"hi\""]),
            "a,\"b,c\",\"say \"\"hi\"\"\""
        );
    }
}
