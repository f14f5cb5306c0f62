//! The module's text: its items formatted by prettyplease, each function's body written in
//! place of the placeholder statement the function's tokens hold.

use std::collections::HashMap;

use proc_macro2::TokenStream;

use super::function::Emitted;
use crate::Formatter;

/// The formatted source of a module whose items are `tokens` and whose functions are
/// `functions`; an error names what went wrong (only a bug in the emitter can cause one).
pub fn format(tokens: TokenStream, functions: &[Emitted], formatter: Formatter) -> Result<String, String> {
    let items = syn::parse2::<syn::File>(tokens).map_err(|e| format!("generated code does not parse: {e}"))?;
    let items = prettyplease::unparse(&items);
    let mut bodies: HashMap<&str, &Emitted> = functions.iter().map(|f| (f.name, f)).collect();
    let mut out = String::with_capacity(items.len() + functions.iter().map(|f| 64 * f.body.len()).sum::<usize>());
    for line in items.split_inclusive('\n') {
        let code = line.trim_start();
        let Some(name) = code.strip_prefix("__nmm_body!(").and_then(|rest| rest.strip_suffix(")\n")) else {
            out.push_str(line);
            continue;
        };
        let function = bodies.remove(name).ok_or_else(|| format!("no body or two for `{name}`"))?;
        let indent = line.len() - code.len();
        for stmt in &function.body {
            match formatter {
                Formatter::Layout => stmt.layout(indent, &mut out),
                Formatter::Prettyplease => stmt.flat(&mut out),
            }
        }
    }
    if let Some(name) = bodies.keys().next() {
        return Err(format!("the body of `{name}` has no place in the module"));
    }
    match formatter {
        Formatter::Layout => Ok(out),
        Formatter::Prettyplease => {
            let file = syn::parse_file(&out).map_err(|e| format!("generated code does not parse: {e}"))?;
            Ok(prettyplease::unparse(&file))
        }
    }
}
