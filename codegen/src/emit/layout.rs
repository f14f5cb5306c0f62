//! Line breaking of generated function bodies, written as text without a parse.
//!
//! A long chain's bodies are tens of thousands of statements; tokenising them and parsing
//! them back with syn only to print them took most of the generation time. Bodies are laid
//! out here instead, with the line-breaking rule prettyplease applies (Oppen's: boxes that
//! break consistently or only where needed, each break taken when what follows it up to the
//! next break does not fit in the line), on the same boxes prettyplease builds for the few
//! constructs a body contains ([`super::syntax`]). The result is the text prettyplease would
//! print, so the module reads the same whichever formats it (checked on every model by the
//! tests with [`crate::Formatter::Prettyplease`]).
//!
//! The sizes are computed over the whole statement before anything is printed (a statement
//! is small) rather than in prettyplease's bounded streaming window; the two agree because a
//! size the window cuts off exceeds the line either way.

/// Width of a line.
const MARGIN: isize = 89;
/// The least room a deeply indented line keeps.
const MIN_SPACE: isize = 60;
/// One level of indentation.
pub const INDENT: isize = 4;
/// The size of what never fits.
const INFINITY: isize = 0xffff;

#[derive(Clone, Copy)]
enum Token {
    /// Text `text[start..end]`.
    Text {
        start: usize,
        end: usize,
    },
    /// A text of no width that no line can hold: forces its boxes to break.
    Unbreakable,
    /// A place to break the line: `blank` spaces if it is not taken; if it is, `pre` (a
    /// trailing comma) ends the line and the next starts `offset` in from the box's indentation.
    Break {
        blank: usize,
        offset: isize,
        pre: Option<char>,
        never: bool,
        if_nonempty: bool,
    },
    /// Opens a box; its lines are indented by `offset` when it breaks, every break of a
    /// consistent box together, an inconsistent box's only where needed.
    Begin {
        offset: isize,
        consistent: bool,
    },
    End,
}

/// One statement's tokens, then its text.
#[derive(Default)]
pub struct Doc {
    tokens: Vec<Token>,
    text: String,
}

#[derive(Clone, Copy)]
enum Frame {
    Fits,
    Broken { indent: usize, consistent: bool },
}

impl Doc {
    /// An empty document.
    pub fn new() -> Doc {
        Doc::default()
    }

    /// Text that is never broken.
    pub fn word(&mut self, s: &str) {
        let start = self.text.len();
        self.text.push_str(s);
        self.tokens.push(Token::Text { start, end: self.text.len() });
    }

    /// Opens a box that breaks only where needed.
    pub fn ibox(&mut self, offset: isize) {
        self.tokens.push(Token::Begin { offset, consistent: false });
    }

    /// Opens a box that breaks everywhere or nowhere.
    pub fn cbox(&mut self, offset: isize) {
        self.tokens.push(Token::Begin { offset, consistent: true });
    }

    /// Closes a box; a box holding nothing but a break vanishes with it.
    pub fn end(&mut self) {
        if let [.., Token::Begin { .. }, Token::Break { .. }] = self.tokens[..] {
            self.tokens.truncate(self.tokens.len() - 2);
            return;
        }
        if let Some(Token::Break { if_nonempty: true, .. }) = self.tokens.last() {
            self.tokens.pop();
        }
        self.tokens.push(Token::End);
    }

    /// Closes a box, breaking it if its content is wider than `max` (struct literals).
    pub fn end_with_max_width(&mut self, max: isize) {
        let mut depth = 1;
        let mut width = 0;
        for token in self.tokens.iter().rev() {
            match *token {
                Token::Begin { .. } => {
                    depth -= 1;
                    if depth == 0 {
                        break;
                    }
                }
                Token::End => depth += 1,
                Token::Text { start, end } => width += (end - start) as isize,
                Token::Break { blank, .. } => width += blank as isize,
                Token::Unbreakable => width += INFINITY,
            }
        }
        if width > max {
            self.tokens.push(Token::Unbreakable);
        }
        self.end();
    }

    fn brk(&mut self, blank: usize, pre: Option<char>, never: bool, if_nonempty: bool) {
        self.tokens.push(Token::Break { blank, offset: 0, pre, never, if_nonempty });
    }

    /// A space, or a line break.
    pub fn space(&mut self) {
        self.brk(1, None, false, false);
    }

    /// Nothing, or a line break.
    pub fn zerobreak(&mut self) {
        self.brk(0, None, false, false);
    }

    /// A break that is never taken (it only ends the preceding break's extent).
    pub fn neverbreak(&mut self) {
        self.brk(0, None, true, false);
    }

    /// A space unless the box closes right after it.
    pub fn space_if_nonempty(&mut self) {
        self.brk(1, None, false, true);
    }

    /// After a list element: `, ` between elements; after the last, a comma only if the
    /// line breaks there.
    pub fn trailing_comma(&mut self, is_last: bool) {
        if is_last {
            self.brk(0, Some(','), false, false);
        } else {
            self.word(",");
            self.space();
        }
    }

    /// [`Doc::trailing_comma`] with a space before the closing delimiter when it fits.
    pub fn trailing_comma_or_space(&mut self, is_last: bool) {
        if is_last {
            self.brk(1, Some(','), false, false);
        } else {
            self.word(",");
            self.space();
        }
    }

    /// Moves the last break's continuation by `by` (a closing delimiter back to its opener).
    pub fn offset(&mut self, by: isize) {
        if let Some(Token::Break { offset, .. }) = self.tokens.last_mut() {
            *offset += by;
        }
    }

    /// The size of each token: a text's width; a box's width up to the first break after it
    /// closes; a break's width up to the next break outside the boxes opened after it.
    fn sizes(&self) -> Vec<isize> {
        let mut sizes = vec![0; self.tokens.len()];
        // Positions (total width before each token) of the tokens whose extent is open.
        let mut open: Vec<usize> = Vec::new();
        let mut total: isize = 0;
        let mut start = vec![0isize; self.tokens.len()];
        let close = |open: &mut Vec<usize>, sizes: &mut Vec<isize>, start: &[isize], total: isize, tokens: &[Token]| {
            let mut depth = 0usize;
            while let Some(&i) = open.last() {
                match tokens[i] {
                    Token::Begin { .. } => {
                        if depth == 0 {
                            break;
                        }
                        open.pop();
                        sizes[i] = total - start[i];
                        depth -= 1;
                    }
                    Token::End => {
                        open.pop();
                        sizes[i] = 1;
                        depth += 1;
                    }
                    Token::Break { .. } => {
                        open.pop();
                        sizes[i] = total - start[i];
                        if depth == 0 {
                            break;
                        }
                    }
                    Token::Text { .. } | Token::Unbreakable => unreachable!("texts are never open"),
                }
            }
        };
        for (i, token) in self.tokens.iter().enumerate() {
            start[i] = total;
            match *token {
                Token::Begin { .. } | Token::End => open.push(i),
                Token::Break { blank, .. } => {
                    close(&mut open, &mut sizes, &start, total, &self.tokens);
                    open.push(i);
                    total += blank as isize;
                }
                Token::Text { start: s, end } => {
                    sizes[i] = (end - s) as isize;
                    total += sizes[i];
                }
                Token::Unbreakable => {
                    sizes[i] = INFINITY;
                    total += INFINITY;
                }
            }
        }
        close(&mut open, &mut sizes, &start, total, &self.tokens);
        sizes
    }

    /// Appends the statement to `out`, starting a line indented by `indent`, and a newline.
    pub fn print(&self, indent: usize, out: &mut String) {
        let sizes = self.sizes();
        let mut frames: Vec<Frame> = Vec::new();
        let mut indent = indent;
        let mut pending = indent;
        let mut space = MARGIN - indent as isize;
        for (token, &size) in self.tokens.iter().zip(&sizes) {
            match *token {
                Token::Begin { offset, consistent } => {
                    if size > space {
                        frames.push(Frame::Broken { indent, consistent });
                        indent = (indent as isize + offset).max(0) as usize;
                    } else {
                        frames.push(Frame::Fits);
                    }
                }
                Token::End => {
                    if let Some(Frame::Broken { indent: outer, .. }) = frames.pop() {
                        indent = outer;
                    }
                }
                Token::Break { blank, offset, pre, never, .. } => {
                    let fits = never
                        || match frames.last() {
                            Some(Frame::Fits) => true,
                            Some(Frame::Broken { consistent: true, .. }) => false,
                            Some(Frame::Broken { consistent: false, .. }) | None => size <= space,
                        };
                    if fits {
                        pending += blank;
                        space -= blank as isize;
                    } else {
                        if let Some(c) = pre {
                            push_indent(out, &mut pending);
                            out.push(c);
                        }
                        out.push('\n');
                        let at = indent as isize + offset;
                        pending = at.max(0) as usize;
                        space = (MARGIN - at).max(MIN_SPACE);
                    }
                }
                Token::Text { start, end } => {
                    push_indent(out, &mut pending);
                    out.push_str(&self.text[start..end]);
                    space -= (end - start) as isize;
                }
                Token::Unbreakable => push_indent(out, &mut pending),
            }
        }
        out.push('\n');
    }
}

fn push_indent(out: &mut String, pending: &mut usize) {
    out.extend(std::iter::repeat_n(' ', *pending));
    *pending = 0;
}
