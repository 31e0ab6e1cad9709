// write_file_atomic (tools/run/output.h) at unit level: the temporary name, then the rename, seen
// from outside. A writer that wrote the final name directly would pass "no .tmp left behind" but
// fails here: the old file must survive every failure whole, and a reader holding the old file
// must never see the new bytes appear in it.
#include <signal.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "run/output.h"

namespace fs = std::filesystem;
using impulse::cli::write_file_atomic;

namespace {
fs::path fresh_dir(const std::string& name) {
    const fs::path d = fs::temp_directory_path() / ("impulse-output-" + std::to_string(getpid())) / name;
    fs::remove_all(d);
    fs::create_directories(d);
    return d;
}

std::string slurp(const fs::path& p) {
    std::ifstream in(p, std::ios::binary);
    std::stringstream s;
    s << in.rdbuf();
    return s.str();
}

void put(const fs::path& p, const std::string& text) {
    std::ofstream(p, std::ios::binary) << text;
}
}  // namespace

TEST_CASE("atomic write: the final name is replaced by a rename, never rewritten in place", "[output]") {
    const fs::path d = fresh_dir("rename");
    const fs::path f = d / "summary.json";
    put(f, "old content\n");
    // A hard link to the old file is what a reader that opened it before the write holds: the
    // old bytes, complete. Written in place (truncate, write), the link would show the new ones.
    fs::create_hard_link(f, d / "reader");
    struct stat before {};
    REQUIRE(stat(f.c_str(), &before) == 0);
    const std::string content(1 << 20, 'x');
    write_file_atomic(f, content);
    struct stat after {};
    REQUIRE(stat(f.c_str(), &after) == 0);
    CHECK(after.st_ino != before.st_ino);
    CHECK(slurp(d / "reader") == "old content\n");
    CHECK(slurp(f) == content);
    CHECK_FALSE(fs::exists(d / "summary.json.tmp"));
}

TEST_CASE("atomic write: a temporary that cannot be opened leaves the old file whole", "[output]") {
    const fs::path d = fresh_dir("open");
    const fs::path f = d / "sweep.csv";
    put(f, "a,b\n1,2\n");
    fs::create_directory(d / "sweep.csv.tmp");  // the temporary's name is taken by a folder
    CHECK_THROWS_WITH(write_file_atomic(f, "c,d\n3,4\n"), Catch::Contains("sweep.csv.tmp"));
    CHECK(slurp(f) == "a,b\n1,2\n");
}

TEST_CASE("atomic write: a rename that fails removes the temporary and leaves the final name alone", "[output]") {
    const fs::path d = fresh_dir("rename-fails");
    const fs::path f = d / "impulse.csv";
    fs::create_directory(f);  // a non-empty folder under the final name: rename(2) refuses
    put(f / "keep", "kept\n");
    CHECK_THROWS_WITH(write_file_atomic(f, "new\n"), Catch::Contains("cannot rename into place"));
    CHECK(fs::is_directory(f));
    CHECK(slurp(f / "keep") == "kept\n");
    CHECK_FALSE(fs::exists(d / "impulse.csv.tmp"));
}

TEST_CASE("atomic write: a write cut short (file size limit, as a full disk) leaves the old file whole", "[output]") {
    // In a child process: RLIMIT_FSIZE of 64 KiB with SIGXFSZ ignored makes write(2) fail past
    // 64 KiB, as a full disk does. The child reports by its exit code: 0 when the writer threw,
    // the old file is intact and no temporary is left; 1 to 3 naming what went wrong.
    const fs::path d = fresh_dir("short");
    const fs::path f = d / "checkpoint.bin";
    const std::string old(10000, 'o');
    put(f, old);
    const pid_t pid = fork();
    REQUIRE(pid >= 0);
    if (pid == 0) {
        signal(SIGXFSZ, SIG_IGN);
        const rlimit lim{64 * 1024, 64 * 1024};
        setrlimit(RLIMIT_FSIZE, &lim);
        int code = 0;
        try {
            write_file_atomic(f, std::string(1 << 20, 'n'));
            code = 1;  // no error reported
        } catch (const std::exception&) {
        }
        if (code == 0 && slurp(f) != old) code = 2;
        if (code == 0 && fs::exists(d / "checkpoint.bin.tmp")) code = 3;
        _exit(code);
    }
    int status = 0;
    REQUIRE(waitpid(pid, &status, 0) == pid);
    REQUIRE(WIFEXITED(status));
    INFO("1: no error, 2: the old file changed, 3: the temporary left behind");
    CHECK(WEXITSTATUS(status) == 0);
    CHECK(slurp(f) == old);
}
