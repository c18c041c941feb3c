//! The one writer of the reports' Markdown tables: a header line, the alignment line,
//! one line per row.

use std::fmt;

/// How a column's cells align (the marker in the line under the header).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Align {
    /// `---`: the renderer's default, left.
    Plain,
    /// `---:`
    Right,
    /// `:---:`
    Center,
}

impl Align {
    fn marker(self) -> &'static str {
        match self {
            Align::Plain => "---",
            Align::Right => "---:",
            Align::Center => ":---:",
        }
    }
}

/// A Markdown table, rendered by [`fmt::Display`]: `| a | b |`, `|---|---:|`, then
/// `| x | y |` per row, every line ending in `\n`. Cells are written as given, unpadded
/// (a `|` inside one must come escaped); a row may have fewer cells than the header.
#[derive(Clone, Debug, PartialEq)]
pub struct Table {
    header: Vec<String>,
    align: Vec<Align>,
    rows: Vec<Vec<String>>,
}

impl Table {
    /// A table of these columns, every one [`Align::Plain`].
    pub fn new(header: &[impl AsRef<str>]) -> Self {
        Table {
            header: header.iter().map(|h| h.as_ref().to_string()).collect(),
            align: vec![Align::Plain; header.len()],
            rows: Vec::new(),
        }
    }

    /// The columns' alignments, one per column.
    pub fn align(mut self, align: &[Align]) -> Self {
        assert_eq!(align.len(), self.header.len(), "one alignment per column");
        self.align = align.to_vec();
        self
    }

    /// Append a row.
    pub fn row(&mut self, cells: Vec<String>) -> &mut Self {
        self.rows.push(cells);
        self
    }
}

fn line<'a>(f: &mut fmt::Formatter, cells: impl Iterator<Item = &'a str>) -> fmt::Result {
    f.write_str("|")?;
    for c in cells {
        write!(f, " {c} |")?;
    }
    f.write_str("\n")
}

impl fmt::Display for Table {
    fn fmt(&self, f: &mut fmt::Formatter) -> fmt::Result {
        line(f, self.header.iter().map(String::as_str))?;
        f.write_str("|")?;
        for a in &self.align {
            write!(f, "{}|", a.marker())?;
        }
        f.write_str("\n")?;
        for r in &self.rows {
            line(f, r.iter().map(String::as_str))?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn header_alignment_and_rows_render_exactly() {
        let mut t = Table::new(&["name", "count", "ok"]).align(&[
            Align::Plain,
            Align::Right,
            Align::Center,
        ]);
        t.row(vec!["a".into(), "1".into(), "yes".into()]).row(vec![
            "b c".into(),
            "22".into(),
            "no".into(),
        ]);
        assert_eq!(
            t.to_string(),
            "| name | count | ok |\n|---|---:|:---:|\n| a | 1 | yes |\n| b c | 22 | no |\n"
        );
    }

    #[test]
    fn columns_default_to_plain_and_a_table_may_have_no_rows() {
        assert_eq!(
            Table::new(&["a", "b"]).to_string(),
            "| a | b |\n|---|---|\n"
        );
    }

    #[test]
    fn cells_are_written_as_given() {
        // Empty cells keep both spaces; short rows stay short; escapes pass through.
        let mut t = Table::new(&["x \\| y", "z"]);
        t.row(vec![String::new(), "1".into()])
            .row(vec!["only".into()]);
        assert_eq!(
            t.to_string(),
            "| x \\| y | z |\n|---|---|\n|  | 1 |\n| only |\n"
        );
    }

    #[test]
    #[should_panic(expected = "one alignment per column")]
    fn alignments_must_match_the_columns() {
        let _ = Table::new(&["a", "b"]).align(&[Align::Right]);
    }
}
