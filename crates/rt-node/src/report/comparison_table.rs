//! The paper's comparison table (Tables 4 and 6): one row per muscle force and one for the
//! net moment; per model the columns Pearson r, F, p, F-crit, NSD/ESD and NRMSE.
//!
//! With one model the columns carry those plain names; with several, side by side, each
//! column name is prefixed with the model's name ("double r", "double F", …).

use nms_core::{compare, Comparison, StatsError};

/// One quantity to compare: a muscle force or the net moment.
#[derive(Debug, Clone)]
pub struct TableRow<'a> {
    /// First-column text, with its unit, e.g. `"TRIlong force (N)"`.
    pub quantity: &'a str,
    pub reference: &'a [f64],
    /// One entry per model, in the table's model order; `None` where that model has no such
    /// quantity (the double-muscle model has only BIClong and TRIlong).
    pub estimates: Vec<Option<&'a [f64]>>,
}

/// A row with its statistics computed.
#[derive(Debug, Clone, PartialEq)]
pub struct ComparedRow {
    pub quantity: String,
    /// One entry per model; `None` is printed as a dash.
    pub comparisons: Vec<Option<Comparison>>,
}

/// Why the table could not be made.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ComparisonError {
    #[error("a comparison table needs at least one model")]
    NoModels,
    #[error("row {quantity:?} has {found} model entries, the table has {expected} models")]
    ModelCountMismatch {
        quantity: String,
        expected: usize,
        found: usize,
    },
    #[error("row {quantity:?}, model {model:?}: {source}")]
    Statistics {
        quantity: String,
        model: String,
        #[source]
        source: StatsError,
    },
}

/// Computes every row's statistics ([`nms_core::compare`]: α = 0.05), then formats them
/// with [`format_table`].
pub fn comparison_table(
    model_names: &[&str],
    rows: &[TableRow<'_>],
) -> Result<String, ComparisonError> {
    format_table(model_names, &compare_rows(model_names, rows)?)
}

/// The statistics of each row and model; the error names the row and the model.
pub fn compare_rows(
    model_names: &[&str],
    rows: &[TableRow<'_>],
) -> Result<Vec<ComparedRow>, ComparisonError> {
    rows.iter()
        .map(|row| {
            check_model_count(model_names, row.quantity, row.estimates.len())?;
            let comparisons = row
                .estimates
                .iter()
                .zip(model_names)
                .map(|(estimate, model)| {
                    estimate
                        .map(|estimate| compare(estimate, row.reference))
                        .transpose()
                        .map_err(|source| ComparisonError::Statistics {
                            quantity: row.quantity.to_owned(),
                            model: (*model).to_owned(),
                            source,
                        })
                })
                .collect::<Result<_, _>>()?;
            Ok(ComparedRow {
                quantity: row.quantity.to_owned(),
                comparisons,
            })
        })
        .collect()
}

/// Column names of one model's block, and whether each is right-aligned (numeric).
const COLUMNS: [(&str, bool); 6] = [
    ("Pearson r", true),
    ("F", true),
    ("p", true),
    ("F-crit", true),
    ("NSD/ESD", false),
    ("NRMSE (%)", true),
];

/// A Markdown table, columns padded so that it also reads as plain text.
///
/// Number formats: r to 4 decimals; F and F-crit to 3; p to 3 decimals, or in scientific
/// notation below 0.001 so that a tiny p does not print as 0.000; NRMSE in percent to 2.
pub fn format_table(model_names: &[&str], rows: &[ComparedRow]) -> Result<String, ComparisonError> {
    if model_names.is_empty() {
        return Err(ComparisonError::NoModels);
    }
    let mut header = vec!["Quantity".to_owned()];
    let mut right_aligned = vec![false];
    for model in model_names {
        for (name, right) in COLUMNS {
            header.push(if model_names.len() == 1 {
                name.to_owned()
            } else {
                format!("{model} {name}")
            });
            right_aligned.push(right);
        }
    }
    let mut body = Vec::with_capacity(rows.len());
    for row in rows {
        check_model_count(model_names, &row.quantity, row.comparisons.len())?;
        let mut cells = vec![row.quantity.clone()];
        for comparison in &row.comparisons {
            match comparison {
                Some(c) => cells.extend(comparison_cells(c)),
                None => cells.extend(std::iter::repeat_n("—".to_owned(), COLUMNS.len())),
            }
        }
        body.push(cells);
    }

    let widths: Vec<usize> = (0..header.len())
        .map(|col| {
            std::iter::once(&header)
                .chain(&body)
                .map(|cells| cells[col].chars().count())
                .max()
                .unwrap_or(0)
                .max(3)
        })
        .collect();
    let mut out = String::new();
    push_line(&mut out, &header, &widths, &right_aligned);
    let rule: Vec<String> = widths
        .iter()
        .zip(&right_aligned)
        .map(|(&w, &right)| {
            if right {
                format!("{}:", "-".repeat(w - 1))
            } else {
                format!(":{}", "-".repeat(w - 1))
            }
        })
        .collect();
    push_line(&mut out, &rule, &widths, &right_aligned);
    for cells in &body {
        push_line(&mut out, cells, &widths, &right_aligned);
    }
    Ok(out)
}

fn comparison_cells(c: &Comparison) -> [String; 6] {
    let p = if c.anova.p_value >= 1e-3 {
        format!("{:.3}", c.anova.p_value)
    } else {
        format!("{:.1e}", c.anova.p_value)
    };
    [
        format!("{:.4}", c.pearson_r),
        format!("{:.3}", c.anova.f_statistic),
        p,
        format!("{:.3}", c.anova.f_critical),
        c.anova.significance().abbreviation().to_owned(),
        format!("{:.2}", 100.0 * c.nrmse),
    ]
}

fn push_line(out: &mut String, cells: &[String], widths: &[usize], right_aligned: &[bool]) {
    out.push('|');
    for ((cell, &width), &right) in cells.iter().zip(widths).zip(right_aligned) {
        let pad = " ".repeat(width - cell.chars().count());
        if right {
            out.push_str(&format!(" {pad}{cell} |"));
        } else {
            out.push_str(&format!(" {cell}{pad} |"));
        }
    }
    out.push('\n');
}

fn check_model_count(
    model_names: &[&str],
    quantity: &str,
    found: usize,
) -> Result<(), ComparisonError> {
    if found == model_names.len() {
        Ok(())
    } else {
        Err(ComparisonError::ModelCountMismatch {
            quantity: quantity.to_owned(),
            expected: model_names.len(),
            found,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nms_core::Anova;

    fn comparison(pearson_r: f64, f: f64, p: f64, f_critical: f64, nrmse: f64) -> Comparison {
        Comparison {
            pearson_r,
            anova: Anova {
                f_statistic: f,
                p_value: p,
                f_critical,
                alpha: 0.05,
                df_between: 1,
                df_within: 4000,
            },
            nrmse,
        }
    }

    fn cells(line: &str) -> Vec<&str> {
        line.trim()
            .trim_matches('|')
            .split('|')
            .map(str::trim)
            .collect()
    }

    #[test]
    fn one_model_table_has_the_paper_columns_and_formats() {
        let rows = [
            ComparedRow {
                quantity: "BIClong force (N)".into(),
                comparisons: vec![Some(comparison(
                    0.998751, 0.2066305, 0.6494460, 3.8437846, 0.0209894,
                ))],
            },
            ComparedRow {
                quantity: "Net moment (N·m)".into(),
                comparisons: vec![Some(comparison(0.41, 14701.5, 2.7748e-8, 7.7086474, 0.3))],
            },
        ];
        let table = format_table(&["arm26"], &rows).unwrap();
        let lines: Vec<&str> = table.lines().collect();
        assert_eq!(lines.len(), 4, "{table}");
        assert_eq!(
            cells(lines[0]),
            [
                "Quantity",
                "Pearson r",
                "F",
                "p",
                "F-crit",
                "NSD/ESD",
                "NRMSE (%)"
            ]
        );
        // The rule row: text columns left-aligned, numbers right-aligned.
        let rule = cells(lines[1]);
        let alignment: String = rule
            .iter()
            .map(|r| if r.ends_with(':') { 'R' } else { 'L' })
            .collect();
        assert_eq!(alignment, "LRRRRLR");
        assert!(rule.iter().all(|r| r.chars().all(|c| c == '-' || c == ':')));
        assert_eq!(
            cells(lines[2]),
            [
                "BIClong force (N)",
                "0.9988",
                "0.207",
                "0.649",
                "3.844",
                "NSD",
                "2.10"
            ]
        );
        // A tiny p keeps its magnitude; p < α makes it ESD.
        assert_eq!(
            cells(lines[3]),
            [
                "Net moment (N·m)",
                "0.4100",
                "14701.500",
                "2.8e-8",
                "7.709",
                "ESD",
                "30.00"
            ]
        );
        // Padding makes every line equally wide, so it reads as plain text too.
        let widths: Vec<usize> = lines.iter().map(|l| l.chars().count()).collect();
        assert!(widths.iter().all(|&w| w == widths[0]), "{table}");
    }

    #[test]
    fn several_models_sit_side_by_side_with_dashes_for_missing_quantities() {
        let rows = [ComparedRow {
            quantity: "TRIlat force (N)".into(),
            comparisons: vec![Some(comparison(0.9, 1.0, 0.5, 3.9, 0.01)), None],
        }];
        let table = format_table(&["arm26", "double"], &rows).unwrap();
        let lines: Vec<&str> = table.lines().collect();
        let header = cells(lines[0]);
        assert_eq!(header.len(), 13);
        assert_eq!(header[1], "arm26 Pearson r");
        assert_eq!(header[7], "double Pearson r");
        assert_eq!(header[12], "double NRMSE (%)");
        let row = cells(lines[2]);
        assert_eq!(
            &row[1..7],
            ["0.9000", "1.000", "0.500", "3.900", "NSD", "1.00"]
        );
        assert_eq!(&row[7..], ["—"; 6]);
    }

    #[test]
    fn table_from_series_shows_the_computed_statistics() {
        let reference: Vec<f64> = (0..50).map(|k| (k as f64 * 0.2).sin()).collect();
        let model: Vec<f64> = reference.iter().map(|r| 0.9 * r + 0.05).collect();
        let rows = [TableRow {
            quantity: "Net moment (N·m)",
            reference: &reference,
            estimates: vec![Some(&model)],
        }];
        let table = comparison_table(&["m"], &rows).unwrap();
        let expected = compare(&model, &reference).unwrap();
        let row_cells = cells(table.lines().nth(2).unwrap());
        assert_eq!(row_cells[1], format!("{:.4}", expected.pearson_r));
        assert_eq!(
            row_cells[1], "1.0000",
            "an affine copy correlates perfectly"
        );
        assert_eq!(row_cells[2], format!("{:.3}", expected.anova.f_statistic));
        assert_eq!(row_cells[6], format!("{:.2}", 100.0 * expected.nrmse));
    }

    #[test]
    fn errors_name_the_row_and_model() {
        let reference = [1.0, 2.0, 3.0];
        let flat = [2.0, 2.0, 2.0];
        let rows = [TableRow {
            quantity: "BRA force (N)",
            reference: &flat,
            estimates: vec![Some(&reference[..])],
        }];
        let err = comparison_table(&["paper"], &rows).unwrap_err();
        assert_eq!(
            err,
            ComparisonError::Statistics {
                quantity: "BRA force (N)".into(),
                model: "paper".into(),
                source: StatsError::Constant { series: 1 },
            }
        );
        assert!(err.to_string().contains("\"BRA force (N)\""));

        let err = comparison_table(&["paper", "double"], &rows).unwrap_err();
        assert!(matches!(
            err,
            ComparisonError::ModelCountMismatch {
                expected: 2,
                found: 1,
                ..
            }
        ));
        assert_eq!(format_table(&[], &[]), Err(ComparisonError::NoModels));
    }
}
