//! `documentation/index.html` of an FMU: what the model is, its section of
//! docs/model.md §2 (and of docs/conventions.md), the robot every FMU shares
//! (docs/model.md §1), converted from the Markdown at build time, and a table of all
//! variables read back from the modelDescription that is in the same archive.

use crate::describe::{ModelDoc, VarDoc};
use pulldown_cmark::{html, Event, HeadingLevel, Options, Parser, Tag, TagEnd};
use quick_xml::escape::escape as esc;
use std::fmt::Write;

const STYLE: &str = "body{font-family:sans-serif;max-width:72em;margin:2em auto;padding:0 1em;line-height:1.4}\
table{border-collapse:collapse;font-size:90%}th,td{border:1px solid #bbb;padding:.2em .5em;text-align:left;vertical-align:top}\
th{background:#eee}code{background:#f4f4f4}td.num{font-family:monospace}h2{margin-top:1.6em}";

const FMI_BEHAVIOUR: &str = r#"
<h2>FMI behaviour</h2>
<ul>
<li>A refused call (wrong state, unknown value reference, NaN or out-of-range value, a fixed parameter
after initialization, invalid parameters at <code>fmi2ExitInitializationMode</code>) returns
<code>fmi2Error</code>, logs why, and changes nothing: the instance stays where it was.</li>
<li>A failed <code>fmi2DoStep</code> puts the instance in the error state; <code>fmi2Reset</code> or
<code>fmi2SetFMUstate</code> recover it.</li>
<li>Logging: the error and warning categories are on by default, every category with
<code>loggingOn = fmi2True</code>; <code>logCalls</code> traces every FMI call.</li>
<li>FMU states can be serialized: the blob is self-contained, versioned and checksummed, and can be
restored in any instance of this same FMU (same GUID), in any process.</li>
</ul>
"#;

/// The contract, the one source of each FMU's notes and of the conventions they share.
const MODEL_MD: &str = include_str!("../../docs/model.md");
/// The decisions the contract leaves open: a model's own section (NhwmmPlant's
/// integrator, accuracy and refused parameters) goes into its page too.
const CONVENTIONS_MD: &str = include_str!("../../docs/conventions.md");

/// A section of a Markdown document: its heading's level and text, and its text from
/// its heading up to the next heading of the same or a higher level.
struct Section<'a> {
    level: usize,
    title: String,
    /// where `text` starts in the document
    start: usize,
    text: &'a str,
}

/// Every section of `md` (headings found by the Markdown parser, so a `#` line in a
/// code block is not one).
fn sections(md: &str) -> Vec<Section<'_>> {
    let mut heads: Vec<(usize, String, usize)> = Vec::new();
    let mut open: Option<(usize, String, usize)> = None;
    for (event, range) in Parser::new_ext(md, Options::ENABLE_TABLES).into_offset_iter() {
        match event {
            Event::Start(Tag::Heading { level, .. }) => {
                open = Some((level as usize, String::new(), range.start));
            }
            Event::Text(t) | Event::Code(t) => {
                if let Some((_, title, _)) = &mut open {
                    title.push_str(&t);
                }
            }
            Event::End(TagEnd::Heading(_)) => heads.extend(open.take()),
            _ => {}
        }
    }
    heads
        .iter()
        .enumerate()
        .map(|(i, (level, title, start))| {
            let end = heads[i + 1..]
                .iter()
                .find(|(l, _, _)| l <= level)
                .map_or(md.len(), |(_, _, s)| *s);
            Section {
                level: *level,
                title: title.clone(),
                start: *start,
                text: &md[*start..end],
            }
        })
        .collect()
}

/// The sections of `md` whose title is `title` or ends with ` {title}` (the
/// model identifier after the section number).
fn find<'a>(md: &'a str, title: &str) -> Option<Section<'a>> {
    let suffix = format!(" {title}");
    sections(md)
        .into_iter()
        .find(|s| s.title == title || s.title.ends_with(&suffix))
}

/// `text` without the tables of variables `nhwmm docs` generates into docs/model.md
/// (between `<!-- BEGIN <Id> variables` and `<!-- END` lines): the page has its own,
/// read from the modelDescription in the same archive, and a line points there. Other
/// generated tables (Table I) stay, without their marker lines.
fn without_generated(text: &str) -> String {
    let mut out = String::new();
    let mut skip = false;
    for line in text.lines() {
        if line.starts_with("<!-- BEGIN") {
            skip = line.contains(" variables ");
            if skip {
                out.push_str("*(The variables: the table at the end of this page.)*\n");
            }
        } else if line.starts_with("<!-- END") {
            skip = false;
        } else if !skip {
            out.push_str(line);
            out.push('\n');
        }
    }
    out
}

/// `section` as HTML under an `<h2>` naming it and its source document, its
/// sub-headings one level below, links into the repository reduced to their text
/// (the page travels in an .fmu without the repository).
fn render(section: &Section, source: &str, s: &mut String) {
    let _ = writeln!(
        s,
        "<h2>{} <small>(docs/{source})</small></h2>",
        esc(&section.title)
    );
    let body = without_generated(section.text);
    let shift = |level: HeadingLevel| {
        let l = (level as usize + 2).saturating_sub(section.level).min(6);
        HeadingLevel::try_from(l).unwrap_or(HeadingLevel::H6)
    };
    let mut in_heading = false;
    let mut dropped_link = false;
    let events = Parser::new_ext(&body, Options::ENABLE_TABLES).filter_map(|e| match e {
        // the section's own heading: the <h2> above
        Event::Start(Tag::Heading { level, .. }) if level as usize == section.level => {
            in_heading = true;
            None
        }
        Event::End(TagEnd::Heading(level)) if in_heading && level as usize == section.level => {
            in_heading = false;
            None
        }
        _ if in_heading => None,
        Event::Start(Tag::Heading {
            level,
            id,
            classes,
            attrs,
        }) => Some(Event::Start(Tag::Heading {
            level: shift(level),
            id,
            classes,
            attrs,
        })),
        Event::End(TagEnd::Heading(level)) => Some(Event::End(TagEnd::Heading(shift(level)))),
        Event::Start(Tag::Link { ref dest_url, .. }) if !dest_url.contains("://") => {
            dropped_link = true;
            None
        }
        Event::End(TagEnd::Link) if dropped_link => {
            dropped_link = false;
            None
        }
        e => Some(e),
    });
    html::push_html(s, events);
}

/// docs/model.md §2's introduction, this model's section of §2 and of
/// docs/conventions.md, if it has them, then what every FMU shares: docs/model.md §1
/// (the robot) and docs/conventions.md §1.
fn model_sections(id: &str, s: &mut String) {
    s.push_str("<p>The sections below are the project's documents (docs/model.md, the contract; docs/conventions.md, the decisions it leaves open); a § number refers to docs/model.md.</p>\n");
    let model_md = sections(MODEL_MD);
    // §2's introduction, what every FMU shares (timing, units), before its first subsection
    if let Some(fmus) = model_md
        .iter()
        .find(|s| s.level == 2 && s.title.starts_with("§2 "))
    {
        let end = sections(fmus.text)
            .iter()
            .find(|sub| sub.level > fmus.level)
            .map_or(fmus.text.len(), |sub| sub.start);
        let intro = Section {
            text: &fmus.text[..end],
            title: fmus.title.clone(),
            ..*fmus
        };
        render(&intro, "model.md", s);
    }
    if let Some(section) = find(MODEL_MD, id) {
        render(&section, "model.md", s);
    }
    if let Some(section) = find(CONVENTIONS_MD, id) {
        render(&section, "conventions.md", s);
    }
    if let Some(robot) = model_md
        .iter()
        .find(|s| s.level == 2 && s.title.starts_with("§1 "))
    {
        render(robot, "model.md", s);
    }
    // what docs/conventions.md decides for every FMU (angles never wrapped, units)
    if let Some(shared) = sections(CONVENTIONS_MD)
        .into_iter()
        .find(|s| s.level == 2 && s.title.starts_with("1. "))
    {
        render(&shared, "conventions.md", s);
    }
}

fn opt(s: &Option<String>) -> String {
    s.as_deref()
        .map(|s| esc(s).into_owned())
        .unwrap_or_default()
}

fn range(v: &VarDoc) -> String {
    match (&v.min, &v.max) {
        (None, None) => String::new(),
        (Some(a), None) => format!("&ge; {}", esc(a)),
        (None, Some(b)) => format!("&le; {}", esc(b)),
        (Some(a), Some(b)) => format!("[{}, {}]", esc(a), esc(b)),
    }
}

fn variable_table(doc: &ModelDoc) -> String {
    let mut s = String::new();
    s.push_str("<table>\n<tr><th>name</th><th>causality</th><th>variability</th><th>type</th><th>unit</th><th>start</th><th>range</th><th>vr</th><th>description</th></tr>\n");
    for v in doc.by_causality() {
        let _ = writeln!(
            s,
            "<tr id=\"{n}\"><td><code>{n}</code></td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td class=\"num\">{}</td><td class=\"num\">{}</td><td class=\"num\">{}</td><td>{}</td></tr>",
            esc(&v.causality),
            esc(&v.variability),
            v.type_name,
            opt(&v.unit),
            opt(&v.start),
            range(v),
            v.value_reference,
            esc(&v.description),
            n = esc(&v.name),
        );
    }
    s.push_str("</table>\n");
    s
}

/// The whole page.
pub fn index_html(doc: &ModelDoc) -> String {
    let count = |c: &str| doc.variables.iter().filter(|v| v.causality == c).count();
    let mut s = String::new();
    let _ = write!(
        s,
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>{id}</title>\n<style>{STYLE}</style>\n</head>\n<body>\n<h1>{id}</h1>\n<p>{desc}</p>\n",
        id = esc(&doc.model_identifier),
        desc = esc(&doc.description),
    );
    s.push_str("<p>Part of <b>nhwmm-fmi</b>: a nonholonomic wheeled mobile manipulator (a differentially driven base carrying a planar two-link arm) delivered as FMI 2.0 Co-Simulation FMUs, after White, Bhatt, Tang, Krovi, <i>Experimental Evaluation of Dynamic Redundancy Resolution in a Nonholonomic Wheeled Mobile Manipulator</i>.</p>\n");
    let _ = write!(
        s,
        "<table>\n<tr><th>FMI</th><td>2.0 Co-Simulation, modelIdentifier <code>{id}</code>, binary for linux64</td></tr>\n<tr><th>GUID</th><td><code>{guid}</code></td></tr>\n<tr><th>version</th><td>{ver} ({tool})</td></tr>\n<tr><th>variables</th><td>{ni} inputs, {no} outputs, {np} parameters</td></tr>\n<tr><th>capabilities</th><td>variable communication step: {vs}; get/set FMU state: {gs}; serialize FMU state: {ss}</td></tr>\n",
        id = esc(&doc.model_identifier),
        guid = esc(&doc.guid),
        ver = esc(&doc.version),
        tool = esc(&doc.generation_tool),
        ni = count("input"),
        no = count("output"),
        np = count("parameter"),
        vs = yes_no(doc.can_handle_variable_step),
        gs = yes_no(doc.can_get_and_set_state),
        ss = yes_no(doc.can_serialize_state),
    );
    if let (Some(h), Some(stop)) = (doc.default_step, doc.default_stop) {
        let _ = writeln!(
            s,
            "<tr><th>default experiment</th><td>step {h} s, stop {stop} s</td></tr>"
        );
    }
    s.push_str("</table>\n");
    model_sections(&doc.model_identifier, &mut s);
    s.push_str(FMI_BEHAVIOUR);
    if !doc.log_categories.is_empty() {
        s.push_str("<h3>Log categories</h3>\n<ul>\n");
        for (name, desc) in &doc.log_categories {
            let _ = writeln!(s, "<li><code>{}</code>: {}</li>", esc(name), esc(desc));
        }
        s.push_str("</ul>\n");
    }
    s.push_str("<h2>Variables</h2>\n<p>As declared in this FMU's modelDescription.xml (value reference <i>vr</i>). Parameters with variability <i>fixed</i> can be set only before <code>fmi2ExitInitializationMode</code>.</p>\n");
    s.push_str(&variable_table(doc));
    s.push_str("</body>\n</html>\n");
    s
}

fn yes_no(b: bool) -> &'static str {
    if b {
        "yes"
    } else {
        "no"
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::describe::fixture;

    fn page(id: &str) -> String {
        let mut doc = fixture::doc(
            "a <b> & c",
            vec![fixture::var("tau_R", "input", "N.m", "0", "torque")],
        );
        doc.model_identifier = id.into();
        index_html(&doc)
    }

    #[test]
    fn escapes_and_lists_every_variable() {
        let html = page("NhwmmPlant");
        assert!(html.contains("a &lt;b&gt; &amp; c"));
        assert!(html.contains("<code>tau_R</code>"));
        assert!(html.contains("N.m"));
    }

    #[test]
    fn each_fmu_gets_its_sections_of_the_docs_and_the_robot() {
        for (id, own) in [
            ("NhwmmPlant", "<h2>§2.1 NhwmmPlant"),
            ("NhwmmController", "<h2>§2.2 NhwmmController"),
            ("NhwmmGateway", "<h2>§2.3 NhwmmGateway"),
            ("NhwmmContactPlant", "<h2>§2.4 NhwmmContactPlant"),
        ] {
            let html = page(id);
            assert!(html.contains(own), "{id}");
            assert!(html.contains("<h2>§2 The FMUs"), "{id}");
            assert!(html.contains("(zero-order hold)"), "{id}");
            assert!(html.contains("<h2>§1 The robot"), "{id}");
            assert!(
                html.contains("<h3>§1.1 Frames, coordinates, signs</h3>"),
                "{id}"
            );
            assert!(
                html.contains("<strong>absolute</strong> link angles"),
                "{id}"
            );
            assert!(html.contains("angles are never\nwrapped"), "{id}");
            // the page's own variable table only, not docs/model.md's generated ones
            // (Table I of §1.8 stays: a table of the parameters' meaning)
            assert_eq!(html.matches("<th>causality</th>").count(), 1, "{id}");
            assert!(!html.contains("BEGIN"), "{id}");
            // links into the repository are reduced to their text
            assert!(!html.contains("href=\"contact.md\""), "{id}");
            assert!(!html.contains("href=\"conventions.md\""), "{id}");
        }
        let plant = page("NhwmmPlant");
        assert!(plant.contains("<strong>The disturbance pulse.</strong>"));
        assert!(plant.contains("<h2>3. NhwmmPlant <small>(docs/conventions.md)</small></h2>"));
        assert!(plant.contains("<strong>Integrator.</strong>"));
        assert!(!page("NhwmmController").contains("<strong>Integrator.</strong>"));
    }

    #[test]
    fn sections_end_at_the_next_heading_of_their_level() {
        let md = "# A\n\n## §1 B\n\nb\n\n```sh\n# not a heading\n```\n\n### §1.1 C\n\nc\n\n## §2 D\n\nd\n";
        let b = find(md, "B").unwrap();
        assert_eq!(b.level, 2);
        assert!(b.text.starts_with("## §1 B") && b.text.contains("### §1.1 C"));
        assert!(b.text.contains("# not a heading") && !b.text.contains("## §2 D"));
        assert_eq!(find(md, "C").unwrap().text, "### §1.1 C\n\nc\n\n");
        assert!(find(md, "E").is_none());
    }
}
