//! The generated section of `docs/BENCHMARKS.md`: everything between two marker lines is
//! written by `cargo xtask bench`; the prose around it is kept byte for byte.

/// First line of the generated section.
pub const BEGIN: &str = "<!-- BEGIN GENERATED: cargo xtask bench -->";
/// Last line of the generated section.
pub const END: &str = "<!-- END GENERATED -->";

/// A marker line of the generated section.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Marker {
    /// [`BEGIN`].
    Begin,
    /// [`END`], which must follow [`BEGIN`].
    End,
}

impl Marker {
    /// The marker's text.
    pub fn text(self) -> &'static str {
        match self {
            Marker::Begin => BEGIN,
            Marker::End => END,
        }
    }

    /// Where the marker is looked for, for error messages.
    pub fn after(self) -> &'static str {
        match self {
            Marker::Begin => "the start of the file",
            Marker::End => "the BEGIN marker",
        }
    }
}

/// The generated section, markers included: the machine, the command and `tables`.
pub fn generated_block(tables: &str, command: &str, cores: usize) -> String {
    format!(
        "{BEGIN}\nMachine: {cores} cores. Command: `cargo xtask bench` (runs `{command}` and the scaling example).\n\n{tables}{END}"
    )
}

/// `md` with its generated section (from the first [`BEGIN`] to the first [`END`] after it,
/// both included) replaced by `block`; every byte before and after is kept.
///
/// # Errors
/// The missing [`Marker`]: no [`BEGIN`], or no [`END`] after it.
pub fn splice(md: &str, block: &str) -> Result<String, Marker> {
    let a = md.find(BEGIN).ok_or(Marker::Begin)?;
    let b = md[a..].find(END).ok_or(Marker::End)? + a;
    Ok(format!("{}{}{}", &md[..a], block, &md[b + END.len()..]))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn check(md: &str, block: &str, want: Result<&str, Marker>) {
        assert_eq!(splice(md, block), want.map(str::to_owned), "input {md:?}");
    }

    #[test]
    fn splice_replaces_exactly_the_marked_section() {
        let before = "# Benchmarks\n\nprose with `code`, ü and trailing spaces  \n\n";
        let after = "\n\n## Later\n\nmore prose\r\nno final newline";
        let md = format!("{before}{BEGIN}\nold table\n| a | b |\n{END}{after}");
        let block = format!("{BEGIN}\nnew\n{END}");
        let out = splice(&md, &block).expect("markers present");
        assert_eq!(out, format!("{before}{block}{after}"));
        assert!(out.starts_with(before) && out.ends_with(after));
        // splicing again changes nothing
        assert_eq!(splice(&out, &block), Ok(out.clone()));
    }

    #[test]
    fn splice_keeps_a_stray_end_before_the_section() {
        let md = format!("intro {END} still prose\n{BEGIN}x{END}tail");
        check(&md, "B", Ok(&format!("intro {END} still prose\nBtail")));
    }

    #[test]
    fn splice_names_the_missing_marker() {
        check("# Benchmarks\n\nno section\n", "B", Err(Marker::Begin));
        check(&format!("prose {END}\n"), "B", Err(Marker::Begin));
        check(
            &format!("prose\n{BEGIN}\nunterminated"),
            "B",
            Err(Marker::End),
        );
        check(&format!("{END}\n{BEGIN}\n"), "B", Err(Marker::End));
        check("", "B", Err(Marker::Begin));
    }

    #[test]
    fn generated_block_is_framed_by_the_markers() {
        let b = generated_block("| t |\n", "cargo bench -p x", 2);
        assert!(b.starts_with(&format!("{BEGIN}\nMachine: 2 cores.")));
        assert!(b.contains("(runs `cargo bench -p x` and the scaling example)"));
        assert!(b.ends_with(&format!("| t |\n{END}")));
        let md = format!("a\n{BEGIN}\n{END}\nz\n");
        let once = splice(&md, &b).expect("markers present");
        assert_eq!(splice(&once, &b), Ok(once.clone()));
        assert_eq!(once.matches(BEGIN).count(), 1);
    }
}
