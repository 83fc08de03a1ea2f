//! The configurations pane's filter (`/`) and jump to the worst (`W`):
//! large designs are navigable.

use crossterm::event::KeyEvent;

use super::edits::{Line, edit_line};
use super::{App, Command, Mode, Pane};
use crate::tui::filter::Filter;

impl App {
    pub(super) fn on_filter_key(
        &mut self,
        key: KeyEvent,
        mut buffer: String,
        out: &mut Vec<Command>,
    ) {
        match edit_line(&key, &mut buffer, &mut self.line_cursor) {
            Line::Cancel => {
                self.mode = Mode::Normal;
                self.set_info("filter unchanged");
            }
            Line::Interrupt => {
                self.mode = Mode::Normal;
                self.ask_quit(out);
            }
            Line::Submit => {
                let names: Vec<String> = self
                    .session
                    .results
                    .as_ref()
                    .map_or(&self.session.study, |r| &*r.snapshot.study)
                    .factors
                    .iter()
                    .map(|f| f.name.clone())
                    .collect();
                match Filter::parse(&buffer, &names) {
                    Err(e) => {
                        self.mode = Mode::Filter { buffer };
                        self.set_error(e);
                    }
                    Ok(filter) => {
                        self.mode = Mode::Normal;
                        self.view.configs.filter = filter;
                        self.reorder_configs();
                        self.view.focus = Pane::Configs;
                        let shown = self.view.configs.order.len();
                        let total = self.view.configs.total;
                        match &self.view.configs.filter {
                            Some(f) => self.set_info(format!(
                                "filter {}: {shown} of {total} configurations",
                                f.text
                            )),
                            None => self.set_info(format!("no filter: all {total} configurations")),
                        }
                    }
                }
            }
            Line::Changed => self.mode = Mode::Filter { buffer },
            Line::Unchanged => {}
        }
    }

    /// The cursor onto the listed configuration with the largest value of
    /// the response and statistic shown.
    pub(super) fn jump_to_worst(&mut self) {
        let worst = self
            .view
            .configs
            .order
            .iter()
            .enumerate()
            .map(|(i, &c)| (i, c, self.config_value(c)))
            .filter(|(.., v)| v.is_finite())
            .max_by(|a, b| a.2.total_cmp(&b.2));
        match worst {
            Some((i, c, v)) => {
                self.view.configs.cursor = i;
                self.view.focus = Pane::Configs;
                let label = self
                    .session
                    .results
                    .as_ref()
                    .map_or("?".to_string(), |r| r.digest.label(c).to_string());
                self.set_info(format!(
                    "worst listed: {label}, {} {} = {} {}",
                    self.view.response,
                    self.session.statistic,
                    crate::report::number::sig(v),
                    self.view.response.unit()
                ));
            }
            None => self.set_error("no configuration listed has a value yet"),
        }
    }
}
