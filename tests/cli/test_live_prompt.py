#!/usr/bin/env python3
"""`impulse live` on a terminal: drives it through a pseudo-terminal (the pty module), as a
person at a shell would, and checks what the terminal shows.
usage: test_live_prompt.py IMPULSE_BIN"""
import fcntl, os, pty, re, select, signal, struct, sys, tempfile, termios, time

BIN = sys.argv[1]
work = tempfile.mkdtemp(prefix="impulse-live-pty-")


class Session:
    def __init__(self, args, env_extra):
        env = dict(os.environ, TERM="xterm", **env_extra)
        self.pid, self.fd = pty.fork()
        if self.pid == 0:
            # As a terminal session has it, whatever started this test (a background job of a
            # non-interactive shell ignores SIGINT, and impulse keeps a signal ignored on entry).
            signal.signal(signal.SIGINT, signal.SIG_DFL)
            os.execve(BIN, [BIN, "live", "--out", os.path.join(work, "live")] + args, env)
        fcntl.ioctl(self.fd, termios.TIOCSWINSZ, struct.pack("HHHH", 40, 200, 0, 0))
        self.seen = ""  # everything the terminal showed
        self.mark = 0   # expect() looks only after this

    def read_some(self, timeout):
        r, _, _ = select.select([self.fd], [], [], timeout)
        if not r:
            return False
        try:
            data = os.read(self.fd, 65536)
        except OSError:  # the other end closed: the process ended
            return None
        if not data:
            return None
        self.seen += data.decode(errors="replace")
        return True

    def expect(self, pattern, timeout=30, what=""):
        end = time.time() + timeout
        while True:
            m = re.compile(pattern).search(self.seen, self.mark)
            if m:
                self.mark = m.end()
                return m
            left = end - time.time()
            if left <= 0 or self.read_some(left) is None:
                fail(f"expected {pattern!r} ({what}); the terminal showed after the last match:\n"
                     + self.seen[self.mark:][-3000:])

    def send(self, text, at_prompt=True):
        # At a prompt, keys go in only once libedit has put the terminal in its own mode (no
        # canonical lines): the prompt is drawn a moment before, and keys that arrive in that
        # moment are echoed by the terminal itself (^[[A) and edited by nobody. tcgetattr on the
        # master reads the terminal's mode. During a run (at_prompt=False) the terminal is left
        # as it is, so Ctrl-C is the terminal's SIGINT.
        if at_prompt:
            end = time.time() + 20
            while termios.tcgetattr(self.fd)[3] & termios.ICANON:
                if time.time() > end:
                    fail("the terminal never left canonical mode at the prompt")
                time.sleep(0.01)
        os.write(self.fd, text.encode())

    def alive(self):
        return os.waitpid(self.pid, os.WNOHANG) == (0, 0)

    def wait_exit(self, timeout=30):
        end = time.time() + timeout
        while time.time() < end:
            pid, status = os.waitpid(self.pid, os.WNOHANG)
            if pid:
                while self.read_some(0.1):
                    pass
                return os.waitstatus_to_exitcode(status)
            self.read_some(0.1)
        os.kill(self.pid, signal.SIGKILL)
        fail("the session did not end; the terminal showed: " + repr(self.seen[-300:]))


def fail(msg):
    print("test_live_prompt: FAIL: " + msg)
    sys.exit(1)


PROMPT = r"impulse> "
s = Session(["--no-history"], {})
s.expect(r"type help for the commands", what="banner")
s.expect(PROMPT, what="first prompt")

# Nothing measured yet: said so, not printed as zeros.
s.send("stats\r")
s.expect(r"flow_velocity not measured yet", what="stats before any run")
s.expect(r"mean_impulse not measured yet")
s.expect(PROMPT)

s.send("run 3000\r")
s.expect(r"ran 3000 collisions: event 3000,", what="run 3000")
s.expect(PROMPT)
# Up recalls the last line; Enter runs it again: the event count doubles.
s.send("\x1b[A\r")
s.expect(r"ran 3000 collisions: event 6000,", what="Up + Enter re-running `run 3000`")
s.expect(PROMPT)
if "^[[A" in s.seen:
    fail("Up was echoed as ^[[A")

# Tab completes a command ("sta" -> "stats") and a steerable key after `set`.
s.send("sta\t\r")
s.expect(r"event 6000, t = [0-9.]+, 6000 collisions since the last change", what="Tab-completed stats")
s.expect(PROMPT)
s.send("set physics.resti\t0.8\r")
s.expect(r"ok: physics\.restitution = 0\.8", what="Tab-completed key")
s.expect(PROMPT)

# Ctrl-C at an idle prompt drops the line being typed and shows a new prompt; the session lives.
s.send("run 5")
time.sleep(0.3)
s.send("\x03")
s.expect(r"\^C\r?\n" + PROMPT, what="a new prompt after Ctrl-C")
time.sleep(0.3)
if not s.alive():
    fail("Ctrl-C at the prompt ended the session")
s.send("stats\r")  # the dropped `run 5` was not run: nothing since the change of restitution
s.expect(r"event 6000, t = [0-9.]+, 0 collisions since the last change", what="stats after Ctrl-C")
s.expect(PROMPT)

# Ctrl-C during a long run stops it (with a progress line shown meanwhile) and returns to the prompt.
s.send("run 1000000000\r")
s.expect(r"run: [0-9]+/1000000000 collisions \([0-9]+%\), [0-9.e+]+ collisions/s", timeout=20,
         what="the progress of a long run")
s.send("\x03", at_prompt=False)
s.expect(r"ran [0-9]+ collisions: event [0-9]+, t = [0-9.]+ \([0-9.e+]+ collisions/s\), interrupted",
         timeout=20, what="the long run stopped by Ctrl-C")
s.expect(PROMPT)
time.sleep(0.3)
if not s.alive():
    fail("Ctrl-C during a run ended the session")
s.send("run 1000\r")  # the next run is not interrupted by the old Ctrl-C
s.expect(r"ran 1000 collisions: event [0-9]+, t = [0-9.]+ \([0-9.e+]+ collisions/s\)\r?\n", what="a run after")
s.expect(PROMPT)

# Ctrl-D at an empty prompt: a newline, exit 0.
s.send("\x04")
code = s.wait_exit()
if code != 0:
    fail(f"Ctrl-D: exit {code}, expected 0")
if not re.search(PROMPT + r"(\^D)?\r?\n$", s.seen):  # libedit may echo ^D, as a tty does
    fail("Ctrl-D did not end with a newline after the prompt: " + repr(s.seen[-80:]))

# The history file: written at the end, read by the next session (Up recalls the last command).
hist = os.path.join(work, "state", "impulse", "history")
s = Session([], {"IMPULSE_HISTORY": hist})
s.expect(PROMPT)
s.send("run 2000\r")
s.expect(r"ran 2000 collisions: event 2000,")
s.expect(PROMPT)
s.send("quit\r")
if s.wait_exit() != 0:
    fail("quit: exit not 0")
# libedit's format: a header line, then one line per entry with blanks written as \040.
if not os.path.exists(hist) or "run 2000" not in open(hist, errors="replace").read().replace("\\040", " "):
    fail("the history file was not written")
s = Session([], {"IMPULSE_HISTORY": hist})
s.expect(PROMPT)
time.sleep(0.5)  # libedit takes the terminal a moment after its first prompt; a person is slower
s.send("\x1b[A\x1b[A\r")  # Up, Up: past `quit` to `run 2000`
s.expect(r"ran 2000 collisions: event 2000,", what="Up recalling the last session's commands")
s.expect(PROMPT)
s.send("\x04")
if s.wait_exit() != 0:
    fail("exit not 0")

# A history file that cannot be written costs nothing.
s = Session([], {"IMPULSE_HISTORY": "/proc/no/such/history"})
s.expect(PROMPT)
s.send("quit\r")
code = s.wait_exit()
if code != 0:
    fail(f"an unwritable history file: exit {code}")

print("test_live_prompt: ok")
