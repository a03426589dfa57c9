//! `bodygen report --fit FIT --out DIR`: a fit's tables and figures gathered
//! into one self-contained HTML page (`DIR/index.html`, figures inlined), for
//! a person to open in a browser.

use std::fmt::Write as _;
use std::path::Path;

use crate::error::Error;
use crate::io::write_file;

/// The page's sections: (file in the fit folder, heading, what it shows).
const SECTIONS: [(&str, &str, &str); 10] = [
    (
        "crossval.svg",
        "Cross-validated model comparison",
        "Log-likelihood per test answer (even target ids) of each model fitted to the training answers (odd ids), per condition and stop, with 95 % bootstrap intervals (like the paper's Fig. 4C).",
    ),
    (
        "subjects.svg",
        "Subjects",
        "Each subject's test log-likelihood per answer under two models (like Fig. 4A); colour: the subject's best model.",
    ),
    (
        "targets.svg",
        "Targets",
        "Each target's log-likelihood per answer with parameters fitted to the other half of the targets (like Fig. 4B).",
    ),
    (
        "recovery-rates.csv",
        "Model recovery",
        "Share of synthetic subjects whose best model (by test log-likelihood; by AIC on all answers) is the one that generated their answers.",
    ),
    (
        "parameters.csv",
        "Parameter recovery",
        "Per generating model: the correlation of each subject's fitted β (all answers) with the true β (and of ln β; and of ln β·(α+1), the scale of LinH's and ParamH's summed distances, which is identified even where α is not), and the share whose discrete parameter was found exactly.",
    ),
    (
        "group.csv",
        "Group fits",
        "Per condition and model, the maximum-likelihood parameters on the training answers and the log-likelihood of the test answers.",
    ),
    (
        "crossval.csv",
        "Cross-validation table",
        "The numbers behind the first figure.",
    ),
    (
        "subjects.csv",
        "Subject fits",
        "Per subject and model: parameters fitted to all the subject's answers, and the test log-likelihood of the fit to their training answers; best_by_test = 1 marks the best model by the latter, best_by_aic = 1 the best by Akaike's criterion on all answers.",
    ),
    (
        "targets.csv",
        "Target scores",
        "Per condition, target and model.",
    ),
    (
        "recovery.csv",
        "Recovery per subject",
        "The generating model and the best-fitting ones.",
    ),
];

fn escape(text: &str) -> String {
    text.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

fn table(csv: &str) -> String {
    let mut out = String::from("<table>");
    for (i, line) in csv.lines().filter(|l| !l.is_empty()).enumerate() {
        let cell = if i == 0 { "th" } else { "td" };
        out.push_str("<tr>");
        for v in line.split(',') {
            let _ = write!(out, "<{cell}>{}</{cell}>", escape(v));
        }
        out.push_str("</tr>");
    }
    out.push_str("</table>");
    out
}

/// Writes `out/index.html` from the fit folder `fit`; returns the page's path.
pub fn write_report(fit: &Path, out: &Path) -> Result<std::path::PathBuf, Error> {
    let required = fit.join("crossval.csv");
    if !required.exists() {
        return Err(Error::Invalid(format!(
            "{}: no crossval.csv; make the fit folder with `bodygen fit --results … --responses … --out {}`",
            fit.display(),
            fit.display()
        )));
    }
    let mut page = String::from(
        r#"<!doctype html><html><head><meta charset="utf-8"><title>bodygen fit report</title><style>body{font-family:sans-serif;max-width:1100px;margin:2em auto;padding:0 1em;color:#222}table{border-collapse:collapse;font-size:12px;margin:0.5em 0 1.5em}td,th{border:1px solid #ccc;padding:2px 6px;text-align:right}th{background:#f0f0ea}section{margin-bottom:2em}.scroll{max-height:420px;overflow:auto;display:inline-block}</style></head><body>"#,
    );
    let _ = write!(
        page,
        "<h1>bodygen: models fitted to observers' answers</h1><p>From <code>{}</code>. Training answers: stimuli with odd target ids; test: even ids; the same split for every model. Log-likelihoods in nats.</p>",
        escape(&fit.display().to_string())
    );
    for (file, heading, what) in SECTIONS {
        let path = fit.join(file);
        if !path.exists() {
            continue;
        }
        let text = std::fs::read_to_string(&path).map_err(|e| Error::io(&path, e))?;
        let body = if file.ends_with(".svg") {
            text
        } else {
            format!("<div class=\"scroll\">{}</div>", table(&text))
        };
        let _ = write!(
            page,
            "<section><h2>{heading}</h2><p>{what} <small>(<code>{file}</code>)</small></p>{body}</section>"
        );
    }
    page.push_str("</body></html>\n");
    let index = out.join("index.html");
    write_file(&index, page.as_bytes())?;
    Ok(index)
}
