//! Every key of the explorer, in one table: [`KEYMAP`] binds keys to
//! [`Action`]s per [`Context`]. The app dispatches through [`action`]; the
//! help overlay draws the same rows, the status line's hints name their
//! keys through [`hints`], and the key table of docs/REFERENCE.md is
//! `markdown_table` (a test checks the reference holds exactly that).
//!
//! A [`Row`] is one line of the help: a label, what it does, and its
//! bindings. A new key is a binding in a row, or a new row; a new pane is a
//! `Context::Pane` whose bindings are looked up before the normal ones; a
//! new modal view is a new context.

use crossterm::event::{KeyCode, KeyEvent, KeyModifiers};

use super::view::Pane;

/// What a key asks for; what it does depends on the pane and mode.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Action {
    /// Quit (asks when there are unsaved edits); from an editor, leave it first.
    Quit,
    OpenHelp,
    CloseHelp,
    NextPane,
    PrevPane,
    Up,
    Down,
    Left,
    Right,
    PageUp,
    PageDown,
    First,
    Last,
    /// Clear the message.
    Dismiss,
    /// Edit the setup cell (or cycle a choice).
    Edit,
    AddFactor,
    DeleteFactor,
    Run,
    CancelRun,
    PrevResponse,
    NextResponse,
    /// Select response `n` (0-based) of the results.
    Response(u8),
    /// Setup pane: open the cell's editor with the character typed.
    TypeIntoCell,
    CycleStatistic,
    CycleSort,
    /// Filter the configurations pane (`/`).
    Filter,
    /// The configurations pane's cursor onto the worst one listed.
    JumpWorst,
    Choose,
    /// Mark the configuration under the cursor to compare the others with
    /// (again on it: unmark).
    Mark,
    Export,
    WritePreset,
    /// Write the HTML design report of the results on screen.
    Report,
    ToggleInteractions,
    TogglePooled,
    /// The Pareto pane: the next ranking (the analysis's, |effect|, %).
    CycleParetoRank,
    /// A calibrated run: calibrated / uncalibrated statistics.
    ToggleCalibration,
    /// Open the checks view.
    OpenChecks,
    /// Open the analysis view.
    OpenAnalysis,
    /// Open the workspace map view.
    OpenMap,
    /// The map view: Δ per cell against the marked configuration, or not.
    MapDelta,
    /// Open the calibration view (a calibrated study's fit).
    OpenCalibration,
    /// Open the Sobol view (variance shares of the selected configuration).
    OpenSobol,
    /// The Sobol view: fold / unfold the groups' members.
    ToggleGroups,
    /// Close the checks, analysis or map view.
    CloseView,
    AddCheck,
    DeleteCheck,
    /// Start the tolerance allocation (if none is going) and open its view.
    Optimize,
    /// Replace the edited study by the allocation (a single configuration).
    ApplyAllocation,
    /// Stop the allocation that is going.
    CancelOptimize,
    /// Undo the last edit of the study.
    Undo,
    /// Redo the edit undone last.
    Redo,
    /// Open the message log.
    OpenLog,
    /// Close the message log.
    CloseLog,
    /// Colours for a light / dark terminal background.
    ToggleTheme,
    /// Repaint the whole screen.
    Redraw,
    /// Suspend to the shell (job control); `fg` resumes.
    Suspend,
    /// Line editor: take the text.
    Submit,
    /// Line editor: leave without taking it.
    Cancel,
    DeleteChar,
    /// Line editor: delete the character at the cursor (Del).
    DeleteForward,
    /// Line editor: move the cursor.
    CursorLeft,
    CursorRight,
    CursorHome,
    CursorEnd,
    ClearLine,
    /// A y/n question: yes, no, or Ctrl-C (no to an overwrite, yes to quitting).
    Yes,
    No,
    Interrupt,
}

/// Where a key is read.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Context {
    /// No editor, question or overlay open, whatever pane has the focus.
    Normal,
    /// Normal with this pane focused: looked up before `Normal`.
    Pane(Pane),
    /// A one-line editor (a setup cell, a file path); unbound printable
    /// keys are typed into it.
    Prompt,
    /// A y/n question on the status line.
    Confirm,
    /// The help overlay.
    Help,
    /// Every mode, looked up first.
    Anywhere,
    /// The checks view (its keys first, then `Normal`'s).
    Checks,
    /// The analysis view (its keys first, then `Normal`'s).
    Analysis,
    /// The map view (its keys first, then `Normal`'s).
    Map,
    /// The allocation view (its keys first, then `Normal`'s).
    Allocation,
    /// The calibration view (its keys first, then `Normal`'s).
    Calibration,
    /// The Sobol view (its keys first, then `Normal`'s).
    Sobol,
    /// The message log (its keys first, then the help's).
    Log,
}

/// A key as bound. Shift is part of the character (`G`, `?`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Key {
    /// A character typed without Ctrl or Alt.
    Char(char),
    /// Ctrl and a character.
    Ctrl(char),
    /// Any other key, whatever the modifiers.
    Code(KeyCode),
}

impl Key {
    pub fn matches(self, event: &KeyEvent) -> bool {
        let m = event.modifiers;
        match self {
            Key::Char(c) => {
                event.code == KeyCode::Char(c)
                    && !m.intersects(KeyModifiers::CONTROL | KeyModifiers::ALT)
            }
            Key::Ctrl(c) => event.code == KeyCode::Char(c) && m.contains(KeyModifiers::CONTROL),
            Key::Code(code) => event.code == code,
        }
    }

    /// How hints name the key.
    pub fn name(self) -> String {
        match self {
            Key::Char(c) => c.to_string(),
            Key::Ctrl(c) => format!("Ctrl-{}", c.to_ascii_uppercase()),
            Key::Code(code) => match code {
                // the same on every platform (crossterm says "Return" on macOS)
                KeyCode::Enter => "Enter".into(),
                KeyCode::Backspace => "Backspace".into(),
                KeyCode::BackTab => "Shift-Tab".into(),
                KeyCode::PageUp => "PgUp".into(),
                KeyCode::PageDown => "PgDn".into(),
                code => code.to_string(),
            },
        }
    }
}

/// A key bound to an action in a context.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Binding {
    pub context: Context,
    pub key: Key,
    pub action: Action,
}

/// One line of the help and of the reference's key table.
#[derive(Clone, Copy, Debug)]
pub struct Row {
    /// The keys as the help names them.
    pub keys: &'static str,
    pub what: &'static str,
    pub bindings: &'static [Binding],
}

const fn bind(context: Context, key: Key, action: Action) -> Binding {
    Binding {
        context,
        key,
        action,
    }
}

use Action as A;
use Context::{
    Allocation, Analysis, Anywhere, Calibration, Checks, Confirm, Help, Log, Map, Normal, Prompt,
    Sobol,
};
use Key::{Char, Code, Ctrl};

const SETUP: Context = Context::Pane(Pane::Setup);
const CONFIGS: Context = Context::Pane(Pane::Configs);

/// The keys, in the help's order.
pub const KEYMAP: &[Row] = &[
    Row {
        keys: "q / Ctrl-C",
        what: "quit (asks y/n when there are unsaved edits)",
        bindings: &[
            bind(Normal, Char('q'), A::Quit),
            bind(Normal, Ctrl('c'), A::Quit),
            bind(Prompt, Ctrl('c'), A::Quit),
            bind(Confirm, Char('q'), A::Quit),
            bind(Confirm, Ctrl('c'), A::Interrupt),
        ],
    },
    Row {
        keys: "?",
        what: "this help (Esc or ? closes it)",
        bindings: &[
            bind(Normal, Char('?'), A::OpenHelp),
            bind(Help, Char('?'), A::CloseHelp),
            bind(Help, Code(KeyCode::Esc), A::CloseHelp),
            bind(Help, Char('q'), A::CloseHelp),
            bind(Help, Ctrl('c'), A::CloseHelp),
        ],
    },
    Row {
        keys: "Tab / Shift-Tab",
        what: "next / previous pane",
        bindings: &[
            bind(Normal, Code(KeyCode::Tab), A::NextPane),
            bind(Normal, Code(KeyCode::BackTab), A::PrevPane),
        ],
    },
    Row {
        keys: "arrows / h j k l",
        what: "move (cells, configurations, scroll lists and this help)",
        bindings: &[
            bind(Normal, Code(KeyCode::Up), A::Up),
            bind(Normal, Code(KeyCode::Down), A::Down),
            bind(Normal, Code(KeyCode::Left), A::Left),
            bind(Normal, Code(KeyCode::Right), A::Right),
            bind(Normal, Char('h'), A::Left),
            bind(Normal, Char('j'), A::Down),
            bind(Normal, Char('k'), A::Up),
            bind(Normal, Char('l'), A::Right),
            bind(Help, Code(KeyCode::Up), A::Up),
            bind(Help, Code(KeyCode::Down), A::Down),
            bind(Help, Char('j'), A::Down),
            bind(Help, Char('k'), A::Up),
        ],
    },
    Row {
        keys: "PgUp PgDn g G",
        what: "page / first / last (also Home, End)",
        bindings: &[
            bind(Normal, Code(KeyCode::PageUp), A::PageUp),
            bind(Normal, Code(KeyCode::PageDown), A::PageDown),
            bind(Normal, Char('g'), A::First),
            bind(Normal, Char('G'), A::Last),
            bind(Normal, Code(KeyCode::Home), A::First),
            bind(Normal, Code(KeyCode::End), A::Last),
            bind(Help, Code(KeyCode::PageUp), A::PageUp),
            bind(Help, Code(KeyCode::PageDown), A::PageDown),
            bind(Help, Char('g'), A::First),
            bind(Help, Char('G'), A::Last),
            bind(Help, Code(KeyCode::Home), A::First),
            bind(Help, Code(KeyCode::End), A::Last),
        ],
    },
    Row {
        keys: "Enter",
        what: "edit the cell (cycles choices) / choose / confirm",
        bindings: &[
            bind(SETUP, Code(KeyCode::Enter), A::Edit),
            bind(CONFIGS, Code(KeyCode::Enter), A::Choose),
            bind(Prompt, Code(KeyCode::Enter), A::Submit),
            bind(Checks, Code(KeyCode::Enter), A::Edit),
            bind(Analysis, Code(KeyCode::Enter), A::Edit),
        ],
    },
    Row {
        keys: "Esc",
        what: "cancel the edit or prompt; close a view",
        bindings: &[
            bind(Prompt, Code(KeyCode::Esc), A::Cancel),
            bind(Confirm, Code(KeyCode::Esc), A::No),
            bind(Normal, Code(KeyCode::Esc), A::Dismiss),
            bind(Checks, Code(KeyCode::Esc), A::CloseView),
            bind(Analysis, Code(KeyCode::Esc), A::CloseView),
            bind(Map, Code(KeyCode::Esc), A::CloseView),
            bind(Allocation, Code(KeyCode::Esc), A::CloseView),
            bind(Calibration, Code(KeyCode::Esc), A::CloseView),
            bind(Sobol, Code(KeyCode::Esc), A::CloseView),
        ],
    },
    Row {
        keys: "Backspace Del",
        what: "while editing: delete the character before / at the cursor",
        bindings: &[
            bind(Prompt, Code(KeyCode::Backspace), A::DeleteChar),
            bind(Prompt, Code(KeyCode::Delete), A::DeleteForward),
        ],
    },
    Row {
        keys: "Ctrl-U",
        what: "while editing: clear the line; ← → Home End move the cursor",
        bindings: &[
            bind(Prompt, Ctrl('u'), A::ClearLine),
            bind(Prompt, Code(KeyCode::Left), A::CursorLeft),
            bind(Prompt, Code(KeyCode::Right), A::CursorRight),
            bind(Prompt, Code(KeyCode::Home), A::CursorHome),
            bind(Prompt, Code(KeyCode::End), A::CursorEnd),
        ],
    },
    Row {
        keys: "y / n",
        what: "answer the question on the status line",
        bindings: &[
            bind(Confirm, Char('y'), A::Yes),
            bind(Confirm, Char('Y'), A::Yes),
            bind(Confirm, Char('n'), A::No),
            bind(Confirm, Char('N'), A::No),
        ],
    },
    Row {
        keys: "a / d",
        what: "setup: add a factor (encoder or tolerance row: make it one) / delete the row (asks y/n); checks: add / delete a check (asks y/n)",
        bindings: &[
            bind(SETUP, Char('a'), A::AddFactor),
            bind(SETUP, Char('d'), A::DeleteFactor),
            bind(Checks, Char('a'), A::AddCheck),
            bind(Checks, Char('d'), A::DeleteCheck),
        ],
    },
    Row {
        keys: "z / Z",
        what: "undo / redo an edit of the study (cells, factors, checks, an applied allocation)",
        bindings: &[
            bind(Normal, Char('z'), A::Undo),
            bind(Normal, Char('Z'), A::Redo),
        ],
    },
    Row {
        keys: "L",
        what: "the message log: what each key did (scrolls; Esc or L closes it)",
        bindings: &[
            bind(Normal, Char('L'), A::OpenLog),
            bind(Log, Char('L'), A::CloseLog),
            bind(Log, Code(KeyCode::Esc), A::CloseLog),
            bind(Log, Char('q'), A::CloseLog),
        ],
    },
    Row {
        keys: "0-9 . -",
        what: "setup pane: edit the cell, starting with that character (a number is typed, never a response key)",
        bindings: &[
            bind(SETUP, Char('0'), A::TypeIntoCell),
            bind(SETUP, Char('1'), A::TypeIntoCell),
            bind(SETUP, Char('2'), A::TypeIntoCell),
            bind(SETUP, Char('3'), A::TypeIntoCell),
            bind(SETUP, Char('4'), A::TypeIntoCell),
            bind(SETUP, Char('5'), A::TypeIntoCell),
            bind(SETUP, Char('6'), A::TypeIntoCell),
            bind(SETUP, Char('7'), A::TypeIntoCell),
            bind(SETUP, Char('8'), A::TypeIntoCell),
            bind(SETUP, Char('9'), A::TypeIntoCell),
            bind(SETUP, Char('.'), A::TypeIntoCell),
            bind(SETUP, Char('-'), A::TypeIntoCell),
        ],
    },
    Row {
        keys: "r",
        what: "run, or restart with the edited settings",
        bindings: &[bind(Normal, Char('r'), A::Run)],
    },
    Row {
        keys: "x",
        what: "cancel the run",
        bindings: &[bind(Normal, Char('x'), A::CancelRun)],
    },
    Row {
        keys: "[ ] or 1-9",
        what: "previous / next response, or response n",
        bindings: &[
            bind(Normal, Char('['), A::PrevResponse),
            bind(Normal, Char(']'), A::NextResponse),
            bind(Normal, Char('1'), A::Response(0)),
            bind(Normal, Char('2'), A::Response(1)),
            bind(Normal, Char('3'), A::Response(2)),
            bind(Normal, Char('4'), A::Response(3)),
            bind(Normal, Char('5'), A::Response(4)),
            bind(Normal, Char('6'), A::Response(5)),
            bind(Normal, Char('7'), A::Response(6)),
            bind(Normal, Char('8'), A::Response(7)),
            bind(Normal, Char('9'), A::Response(8)),
        ],
    },
    Row {
        keys: "s",
        what: "cycle the statistic: std, mean, rms, p95",
        bindings: &[bind(Normal, Char('s'), A::CycleStatistic)],
    },
    Row {
        keys: "u",
        what: "calibrated study: the panes show the robots calibrated / uncalibrated",
        bindings: &[bind(Normal, Char('u'), A::ToggleCalibration)],
    },
    Row {
        keys: "F",
        what: "calibrated study: the fit (condition, convergence, probe residual, fitted − true)",
        bindings: &[
            bind(Normal, Char('F'), A::OpenCalibration),
            bind(Calibration, Char('F'), A::CloseView),
            bind(Calibration, Char('q'), A::CloseView),
        ],
    },
    Row {
        keys: "T",
        what: "colours for a light / dark terminal background (also DELTATOL_THEME=light or dark)",
        bindings: &[bind(Normal, Char('T'), A::ToggleTheme)],
    },
    Row {
        keys: "o",
        what: "cycle the configurations' sort order",
        bindings: &[bind(Normal, Char('o'), A::CycleSort)],
    },
    Row {
        keys: "/",
        what: "filter the configurations: labels (abc), levels (l1+ s-), pass, fail; words all hold; empty clears",
        bindings: &[bind(Normal, Char('/'), A::Filter)],
    },
    Row {
        keys: "W",
        what: "the cursor onto the worst configuration listed (largest value shown)",
        bindings: &[bind(Normal, Char('W'), A::JumpWorst)],
    },
    Row {
        keys: "c",
        what: "choose the selected configuration",
        bindings: &[bind(Normal, Char('c'), A::Choose)],
    },
    Row {
        keys: "m",
        what: "mark the selected configuration: the others show Δ = it − marked ± u, paired, and the histogram overlays the marked one (m on it again unmarks)",
        bindings: &[bind(Normal, Char('m'), A::Mark)],
    },
    Row {
        keys: "M d",
        what: "map: where in the working volume the error is, for the selected configuration; d in it: Δ per cell vs the marked one (m), = within 2u",
        bindings: &[
            bind(Normal, Char('M'), A::OpenMap),
            bind(Map, Char('d'), A::MapDelta),
            bind(Map, Char('M'), A::CloseView),
            bind(Map, Char('q'), A::CloseView),
        ],
    },
    Row {
        keys: "S",
        what: "Sobol view: which input causes what share of the variance (S, ST ± u), for the selected configuration, computed in the background (S, q or Esc closes and stops it)",
        bindings: &[
            bind(Normal, Char('S'), A::OpenSobol),
            bind(Sobol, Char('S'), A::CloseView),
            bind(Sobol, Char('q'), A::CloseView),
        ],
    },
    Row {
        keys: "f",
        what: "Sobol view: fold / unfold the groups (chains, encoders, user groups) into their inputs",
        bindings: &[bind(Sobol, Char('f'), A::ToggleGroups)],
    },
    Row {
        keys: "e",
        what: "export the chosen configuration to TOML",
        bindings: &[bind(Normal, Char('e'), A::Export)],
    },
    Row {
        keys: "H",
        what: "write the HTML design report of the results on screen",
        bindings: &[bind(Normal, Char('H'), A::Report)],
    },
    Row {
        keys: "w",
        what: "write the edited study to TOML",
        bindings: &[bind(Normal, Char('w'), A::WritePreset)],
    },
    Row {
        keys: "i",
        what: "main effects / two-way interactions",
        bindings: &[bind(Normal, Char('i'), A::ToggleInteractions)],
    },
    Row {
        keys: "p",
        what: "histogram: selected configuration / all pooled",
        bindings: &[bind(Normal, Char('p'), A::TogglePooled)],
    },
    Row {
        keys: "P",
        what: "rank the Pareto by |t|, |effect|, %",
        bindings: &[bind(Normal, Char('P'), A::CycleParetoRank)],
    },
    Row {
        keys: "Ctrl-L Ctrl-Z",
        what: "redraw the whole screen / suspend to the shell (fg resumes)",
        bindings: &[
            bind(Anywhere, Ctrl('l'), A::Redraw),
            bind(Anywhere, Ctrl('z'), A::Suspend),
        ],
    },
    Row {
        keys: "C",
        what: "checks: see and edit them (response, statistic, limit)",
        bindings: &[
            bind(Normal, Char('C'), A::OpenChecks),
            bind(Checks, Char('C'), A::CloseView),
            bind(Checks, Char('q'), A::CloseView),
        ],
    },
    Row {
        keys: "A",
        what: "analysis: ANOVA, % contribution, Lenth, reduced model; edit alpha, pool_order",
        bindings: &[
            bind(Normal, Char('A'), A::OpenAnalysis),
            bind(Analysis, Char('A'), A::CloseView),
            bind(Analysis, Char('q'), A::CloseView),
        ],
    },
    Row {
        keys: "O",
        what: "tolerance allocation: cheapest tolerances meeting the checks (Enter applies, asking y/n; x stops)",
        bindings: &[
            bind(Normal, Char('O'), A::Optimize),
            bind(Allocation, Char('O'), A::CloseView),
            bind(Allocation, Char('q'), A::CloseView),
            bind(Allocation, Code(KeyCode::Enter), A::ApplyAllocation),
            bind(Allocation, Char('x'), A::CancelOptimize),
        ],
    },
];

fn bindings() -> impl Iterator<Item = &'static Binding> {
    KEYMAP.iter().flat_map(|row| row.bindings)
}

/// The action of `event` in the first of `contexts` that binds it.
pub fn action(contexts: &[Context], event: &KeyEvent) -> Option<Action> {
    contexts.iter().find_map(|context| {
        bindings()
            .find(|b| b.context == *context && b.key.matches(event))
            .map(|b| b.action)
    })
}

/// The character a key types into an editor (none with Ctrl or Alt).
pub fn typed(event: &KeyEvent) -> Option<char> {
    match event.code {
        KeyCode::Char(c) if Key::Char(c).matches(event) => Some(c),
        _ => None,
    }
}

/// The first key bound to `action` in one of `contexts` (as hints name it).
pub fn key_name(contexts: &[Context], action: Action) -> String {
    contexts
        .iter()
        .find_map(|context| {
            bindings()
                .find(|b| b.context == *context && b.action == action)
                .map(|b| b.key.name())
        })
        .unwrap_or_else(|| "?".into())
}

/// Normal mode in any pane: `Normal`, then every `Pane`.
pub fn anywhere() -> Vec<Context> {
    std::iter::once(Normal)
        .chain(Pane::ALL.map(Context::Pane))
        .collect()
}

/// The key of `action` in normal mode, for messages ("press r to run").
pub fn normal_key(action: Action) -> String {
    key_name(&anywhere(), action)
}

/// A hint line: `key word` per entry (several actions: their keys
/// joined by a space), separated by ` · `.
pub fn hints(contexts: &[Context], entries: &[(&[Action], &str)]) -> String {
    entries
        .iter()
        .map(|(actions, word)| {
            let keys: Vec<String> = actions.iter().map(|a| key_name(contexts, *a)).collect();
            format!("{} {word}", keys.join(" "))
        })
        .collect::<Vec<_>>()
        .join(" · ")
}

/// The hints of the status line in normal mode.
pub const NORMAL_HINTS: &[(&[Action], &str)] = &[
    (&[A::OpenHelp], "help"),
    (&[A::Quit], "quit"),
    (&[A::Run], "run"),
    (&[A::CancelRun], "cancel"),
    (&[A::NextPane], "pane"),
    (&[A::Edit], "edit"),
    (&[A::PrevResponse, A::NextResponse], "response"),
    (&[A::CycleStatistic], "stat"),
    (&[A::Choose], "choose"),
    (&[A::Export], "export"),
    (&[A::WritePreset], "write"),
];

/// The hints while a setup cell is edited.
pub const EDIT_HINTS: &[(&[Action], &str)] = &[
    (&[A::Submit], "confirm"),
    (&[A::Cancel], "cancel"),
    (&[A::ClearLine], "clear"),
];

/// The hints of the path prompt.
pub const PROMPT_HINTS: &[(&[Action], &str)] = &[(&[A::Submit], "write"), (&[A::Cancel], "cancel")];

/// The filter editor's hint line.
pub const FILTER_HINTS: &[(&[Action], &str)] = &[
    (&[A::Submit], "filter (empty: all)"),
    (&[A::Cancel], "cancel"),
];

/// The contexts of normal mode with `pane` focused, in lookup order.
pub fn normal(pane: Pane) -> [Context; 2] {
    [Context::Pane(pane), Normal]
}

#[cfg(test)]
mod tests;
