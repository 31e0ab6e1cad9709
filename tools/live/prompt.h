// The prompt of `impulse live` when stdin is a terminal: Debian's libedit through its
// readline-compatible API, with history, Tab completion (commands; scene keys after `set`; file
// names after save, load, frame, plot) and Ctrl-C as a shell has it: at the prompt it drops the
// line and shows a new prompt, during `run N` it stops that run at the next window. From a pipe
// none of this is used (cmd_live.cpp reads with std::getline), so scripts see no change.
#pragma once
#include <string>
#include <vector>

namespace impulse::cli {

struct PromptRead {
    enum Kind { Line, Interrupted, End } kind = End;  // Interrupted: Ctrl-C; End: Ctrl-D or SIGTERM
    std::string text;
};

class LinePrompt {
public:
    // `history_file` empty: history within the session only. A file that cannot be read or
    // written is ignored (the session never fails for it).
    LinePrompt(std::string prompt, std::vector<std::string> commands, std::vector<std::string> keys,
               std::string history_file);
    ~LinePrompt();  // writes the history file
    LinePrompt(const LinePrompt&) = delete;
    LinePrompt& operator=(const LinePrompt&) = delete;
    PromptRead read();

private:
    std::string prompt_, history_file_;
};

// The history file by default: $IMPULSE_HISTORY if set (empty: none), else
// $XDG_STATE_HOME/impulse/history, else ~/.local/state/impulse/history.
std::string default_history_file();

// SIGINT for a terminal session: recorded in a flag of its own that the run loop polls and the
// prompt clears, so Ctrl-C never ends the session. SIGTERM keeps run/interrupt.h's handler.
// A SIGINT ignored on entry stays ignored.
void install_prompt_sigint();
bool prompt_sigint();
void clear_prompt_sigint();

}  // namespace impulse::cli
