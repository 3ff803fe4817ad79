//! A CSV reader that knows nothing of imulab, strict to RFC 4180 (fields separated by commas,
//! records by line ends, `"` quoting with `""` escapes, no comment lines): what pandas, numpy
//! and x-io's tools expect of a recording. Used with `#[path]` by the tests that check that
//! imulab's recordings open elsewhere.

/// The records of `text`: line ends `\r\n` or `\n` (RFC 4180 says CRLF; every reader takes
/// LF), a last line end optional. `Err` on a quote that is not closed or text after a closing
/// quote.
pub fn records(text: &str) -> Result<Vec<Vec<String>>, String> {
    let mut out = Vec::new();
    let mut record = Vec::new();
    let mut field = String::new();
    let mut chars = text.chars().peekable();
    let mut quoted = false;
    let mut after_quote = false;
    let mut line = 1;
    while let Some(c) = chars.next() {
        if quoted {
            match c {
                '"' if chars.peek() == Some(&'"') => {
                    chars.next();
                    field.push('"');
                }
                '"' => {
                    quoted = false;
                    after_quote = true;
                }
                _ => field.push(c),
            }
            continue;
        }
        match c {
            ',' => {
                record.push(std::mem::take(&mut field));
                after_quote = false;
            }
            '\r' if chars.peek() == Some(&'\n') => {}
            '\n' => {
                record.push(std::mem::take(&mut field));
                out.push(std::mem::take(&mut record));
                after_quote = false;
                line += 1;
            }
            '"' if field.is_empty() && !after_quote => quoted = true,
            _ if after_quote => return Err(format!("line {line}: text after a closing quote")),
            '"' => return Err(format!("line {line}: a quote inside an unquoted field")),
            _ => field.push(c),
        }
    }
    if quoted {
        return Err(format!("line {line}: a quoted field is not closed"));
    }
    if !field.is_empty() || !record.is_empty() {
        record.push(field);
        out.push(record);
    }
    Ok(out)
}

/// Check `bytes` as a plain numeric CSV: line 1 the header (names, none of them a number),
/// every row with the header's column count, every value a number (an empty field, a sensor
/// a row lacks, allowed). Returns the header and the rows (`NaN` for empty fields).
pub fn check_numeric_csv(bytes: &[u8]) -> (Vec<String>, Vec<Vec<f64>>) {
    let text = std::str::from_utf8(bytes).expect("UTF-8");
    let mut records = records(text).expect("RFC 4180").into_iter();
    let header = records.next().expect("a header on line 1");
    assert!(header.len() >= 2, "header {header:?}");
    for name in &header {
        assert!(
            !name.is_empty() && name.trim().parse::<f64>().is_err() && !name.starts_with('#'),
            "line 1 is not a header of names: {header:?}"
        );
    }
    let rows: Vec<Vec<f64>> = records
        .enumerate()
        .map(|(i, r)| {
            assert_eq!(
                r.len(),
                header.len(),
                "row {} has {} fields",
                i + 2,
                r.len()
            );
            r.iter()
                .map(|f| {
                    if f.is_empty() {
                        f64::NAN
                    } else {
                        f.parse::<f64>()
                            .unwrap_or_else(|_| panic!("row {}: {f:?} is not a number", i + 2))
                    }
                })
                .collect()
        })
        .collect();
    assert!(!rows.is_empty(), "no rows");
    (header, rows)
}
