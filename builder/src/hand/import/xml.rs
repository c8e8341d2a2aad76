//! Small helpers over `roxmltree` for the description readers: attributes parsed as numbers
//! with errors that name the file, the line and the element.

use super::ImportError;
use std::path::Path;

/// A parsed document and the file it came from, for error messages.
pub(crate) struct XmlContext<'a, 'input> {
    doc: &'a roxmltree::Document<'input>,
    file: String,
}

impl<'a, 'input> XmlContext<'a, 'input> {
    pub fn new(doc: &'a roxmltree::Document<'input>, path: &Path) -> Self {
        XmlContext {
            doc,
            file: path.display().to_string(),
        }
    }

    /// An error at `node`: "<file>:<line>: <element>: reason".
    pub fn invalid(&self, node: roxmltree::Node, reason: &str) -> ImportError {
        ImportError::Invalid {
            file: self.file.clone(),
            line: line(self.doc, node),
            reason: format!("<{}>: {reason}", node.tag_name().name()),
        }
    }
}

/// Parses XML text, mapping the parser's error (which carries its position) to the file.
pub(crate) fn parse_document<'input>(
    text: &'input str,
    path: &Path,
) -> Result<roxmltree::Document<'input>, ImportError> {
    let opts = roxmltree::ParsingOptions {
        allow_dtd: true,
        ..roxmltree::ParsingOptions::default()
    };
    roxmltree::Document::parse_with_options(text, opts).map_err(|e| ImportError::Xml {
        file: path.display().to_string(),
        message: e.to_string(),
    })
}

/// 1-based line of a node's start.
pub(crate) fn line(doc: &roxmltree::Document, node: roxmltree::Node) -> u32 {
    doc.text_pos_at(node.range().start).row
}

/// The first child element called `tag`.
pub(crate) fn child<'a, 'input>(
    node: roxmltree::Node<'a, 'input>,
    tag: &str,
) -> Option<roxmltree::Node<'a, 'input>> {
    node.children().find(|n| n.has_tag_name(tag))
}

/// A required attribute.
pub(crate) fn attr<'a>(
    cx: &XmlContext,
    node: roxmltree::Node<'a, '_>,
    name: &str,
) -> Result<&'a str, ImportError> {
    node.attribute(name)
        .ok_or_else(|| cx.invalid(node, &format!("missing attribute \"{name}\"")))
}

/// Whitespace-separated finite numbers.
pub(crate) fn numbers(text: &str) -> Option<Vec<f64>> {
    text.split_whitespace()
        .map(|t| t.parse::<f64>().ok().filter(|v| v.is_finite()))
        .collect()
}

/// A required attribute holding one finite number.
pub(crate) fn attr_f64(
    cx: &XmlContext,
    node: roxmltree::Node,
    name: &str,
) -> Result<f64, ImportError> {
    let text = attr(cx, node, name)?;
    match numbers(text).as_deref() {
        Some([v]) => Ok(*v),
        _ => Err(cx.invalid(
            node,
            &format!("{name}=\"{text}\": expected one finite number"),
        )),
    }
}

/// A required attribute holding exactly N finite numbers.
pub(crate) fn attr_vec<const N: usize>(
    cx: &XmlContext,
    node: roxmltree::Node,
    name: &str,
) -> Result<[f64; N], ImportError> {
    let text = attr(cx, node, name)?;
    numbers(text)
        .and_then(|v| <[f64; N]>::try_from(v).ok())
        .ok_or_else(|| {
            cx.invalid(
                node,
                &format!("{name}=\"{text}\": expected {N} finite numbers"),
            )
        })
}
