//! Plain-text tables for the terminal: aligned columns, a unit on every number (in the column
//! header, or in a `unit` column), numbers formatted to a fixed count of significant digits.

use std::fmt;

/// A table of text cells. The first column is left-aligned (names), the others right-aligned
/// (numbers); a header rule separates the header from the rows.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Table {
    pub title: Option<String>,
    pub headers: Vec<String>,
    pub rows: Vec<Vec<String>>,
}

impl Table {
    /// A table with these column headers (put the unit in the header: `t_diff [Gyr]`).
    pub fn new<S: AsRef<str>>(headers: &[S]) -> Self {
        Self {
            title: None,
            headers: headers.iter().map(|h| h.as_ref().to_string()).collect(),
            rows: Vec::new(),
        }
    }

    /// The same table with a title line above it.
    pub fn titled(mut self, title: impl Into<String>) -> Self {
        self.title = Some(title.into());
        self
    }

    /// Append a row (missing cells are blank, extra cells are kept and widen the table).
    pub fn push_row<S: Into<String>>(&mut self, cells: impl IntoIterator<Item = S>) {
        self.rows.push(cells.into_iter().map(Into::into).collect());
    }

    fn widths(&self) -> Vec<usize> {
        let columns = self
            .rows
            .iter()
            .map(Vec::len)
            .chain([self.headers.len()])
            .max()
            .unwrap_or(0);
        (0..columns)
            .map(|c| {
                self.rows
                    .iter()
                    .chain([&self.headers])
                    .filter_map(|row| row.get(c))
                    .map(|cell| cell.chars().count())
                    .max()
                    .unwrap_or(0)
            })
            .collect()
    }
}

impl fmt::Display for Table {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let widths = self.widths();
        if let Some(title) = &self.title {
            writeln!(f, "{title}")?;
        }
        let line = |f: &mut fmt::Formatter<'_>, row: &[String]| -> fmt::Result {
            let mut out = String::new();
            for (c, width) in widths.iter().enumerate() {
                let cell = row.get(c).map_or("", String::as_str);
                let pad = width - cell.chars().count();
                if c > 0 {
                    out.push_str("  ");
                }
                if c == 0 {
                    out.push_str(cell);
                    out.push_str(&" ".repeat(pad));
                } else {
                    out.push_str(&" ".repeat(pad));
                    out.push_str(cell);
                }
            }
            writeln!(f, "  {}", out.trim_end())
        };
        line(f, &self.headers)?;
        let rule: usize = widths.iter().sum::<usize>() + 2 * widths.len().saturating_sub(1);
        writeln!(f, "  {}", "-".repeat(rule))?;
        for row in &self.rows {
            line(f, row)?;
        }
        Ok(())
    }
}

/// `x` to `digits` significant digits: fixed notation for 1e-3 <= |x| < 1e5, scientific
/// otherwise (`1.234e7`); "inf", "-inf", "NaN" and "0" as such.
pub fn number(x: f64, digits: usize) -> String {
    let digits = digits.max(1);
    if !x.is_finite() {
        return format!("{x}");
    }
    if x == 0.0 {
        return "0".to_string();
    }
    let exponent = x.abs().log10().floor() as i32;
    if (-3..5).contains(&exponent) {
        let decimals = (digits as i32 - 1 - exponent).max(0) as usize;
        format!("{x:.decimals$}")
    } else {
        format!("{x:.*e}", digits - 1)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn columns_line_up_whatever_the_cell_widths() {
        let mut table = Table::new(&["quantity", "value [kpc]"]).titled("T");
        table.push_row(["r", "6.571"]);
        table.push_row(["a much longer name", "10"]);
        let text = table.to_string();
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines[0], "T");
        // Every row (header, rule, data) ends at the same column: numbers are right-aligned.
        let ends: Vec<usize> = lines[1..].iter().map(|l| l.chars().count()).collect();
        assert!(ends.iter().all(|&e| e == ends[0]), "{text}");
        assert!(
            lines[3].ends_with("6.571") && lines[4].ends_with("10"),
            "{text}"
        );
    }

    #[test]
    fn numbers_keep_the_significant_digits_asked_for() {
        assert_eq!(number(6.571428, 4), "6.571");
        assert_eq!(number(529.0, 4), "529.0");
        assert_eq!(number(0.0012345, 3), "0.00123");
        assert_eq!(number(2.52e7, 3), "2.52e7");
        assert_eq!(number(-1.5e-5, 2), "-1.5e-5");
        assert_eq!(number(f64::INFINITY, 3), "inf");
        assert_eq!(number(0.0, 3), "0");
    }
}
