//! The path generated code uses for the runtime crate.
//!
//! Emission writes `::nmm_runtime::…` everywhere; a crate that reaches the runtime through
//! another path (a re-export such as `::nmm::runtime`) gets every occurrence rewritten here,
//! on tokens, so names and doc strings that happen to contain the text are never touched.

use proc_macro2::{Group, Spacing, TokenStream, TokenTree};

/// The default path of the runtime crate in generated code.
pub const DEFAULT_RUNTIME: &str = "::nmm_runtime";

/// Whether `path` is identifiers joined by `::`, optionally starting with `::`.
pub fn is_path(path: &str) -> bool {
    let body = path.strip_prefix("::").unwrap_or(path);
    !body.is_empty()
        && body.split("::").all(|s| {
            let mut c = s.chars();
            c.next().is_some_and(|ch| ch.is_ascii_alphabetic() || ch == '_')
                && c.all(|ch| ch.is_ascii_alphanumeric() || ch == '_')
        })
}

/// Parses a runtime path: `::a::b` or `crate::a` (segments are identifiers).
pub fn parse_path(path: &str) -> Result<TokenStream, String> {
    let body = path.strip_prefix("::").unwrap_or(path);
    let valid = is_path(path);
    let absolute = path.starts_with("::") || body.starts_with("crate::") || body == "crate";
    if !valid || !absolute {
        return Err(format!(
            "runtime path `{path}` must be absolute, like `::nmm_runtime`, `::nmm::runtime` or `crate::runtime`"
        ));
    }
    path.parse::<TokenStream>().map_err(|e| format!("runtime path `{path}`: {e}"))
}

/// `tokens` with every `::nmm_runtime` replaced by `path`.
pub fn rebase(tokens: TokenStream, path: &TokenStream) -> TokenStream {
    let trees: Vec<TokenTree> = tokens.into_iter().collect();
    let mut out = Vec::with_capacity(trees.len());
    let mut i = 0;
    while i < trees.len() {
        if let [TokenTree::Punct(a), TokenTree::Punct(b), TokenTree::Ident(id), ..] = &trees[i..] {
            if a.as_char() == ':' && a.spacing() == Spacing::Joint && b.as_char() == ':' && id == "nmm_runtime" {
                out.extend(path.clone());
                i += 3;
                continue;
            }
        }
        out.push(match &trees[i] {
            TokenTree::Group(g) => {
                let mut group = Group::new(g.delimiter(), rebase(g.stream(), path));
                group.set_span(g.span());
                TokenTree::Group(group)
            }
            t => t.clone(),
        });
        i += 1;
    }
    out.into_iter().collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use quote::quote;

    #[test]
    fn every_runtime_path_is_rewritten_and_nothing_else() {
        let path = parse_path("::nmm::runtime").unwrap();
        let code = quote! { fn f(x: ::nmm_runtime::nalgebra::SVector<T, 2>) -> [::nmm_runtime::X; 1] { nmm_runtime(); "::nmm_runtime" } };
        let got = rebase(code, &path).to_string();
        assert_eq!(got.matches(":: nmm :: runtime").count(), 2, "{got}");
        assert!(got.contains("nmm_runtime ()") && got.contains("\"::nmm_runtime\""), "{got}");
    }

    #[test]
    fn relative_paths_are_refused() {
        assert!(parse_path("nmm_runtime").is_err());
        assert!(parse_path("::").is_err());
        assert!(parse_path("::a b").is_err());
        assert!(parse_path("crate::runtime").is_ok());
    }
}
