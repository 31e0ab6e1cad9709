// Checkpoints: the complete state of a run as bytes, so that a run stopped and resumed gives the
// same events, bit for bit, as one that never stopped. Plain little-endian memory images of the
// state arrays (checkpoints are for the same binary on the same kind of machine, like the
// determinism guarantee itself), framed by a magic, a version and a length per field so a
// truncated or foreign file is refused with a clear message instead of being half-read, and
// sealed by a 64-bit FNV-1a checksum of everything before it (the last 8 bytes): a flipped or
// appended byte anywhere is refused before any of the state is used, instead of resuming into
// different results or reading a corrupted length or index.
#pragma once
#include <cstdint>
#include <cstring>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <vector>

namespace impulse {

inline std::uint64_t checkpoint_checksum(const char* p, std::size_t n) {
    std::uint64_t h = 1469598103934665603ull;
    for (std::size_t k = 0; k < n; ++k) {
        h ^= static_cast<unsigned char>(p[k]);
        h *= 1099511628211ull;
    }
    return h;
}

struct CheckpointError : std::runtime_error {
    using std::runtime_error::runtime_error;
};

class CheckpointWriter {
public:
    template <class T>
    void pod(const T& x) {
        static_assert(std::is_trivially_copyable_v<T>);
        raw(&x, sizeof(T));
    }
    template <class T>
    void vec(const std::vector<T>& v) {
        static_assert(std::is_trivially_copyable_v<T>);
        pod(static_cast<std::uint64_t>(v.size()));
        raw(v.data(), v.size() * sizeof(T));
    }
    void str(const std::string& s) {
        pod(static_cast<std::uint64_t>(s.size()));
        raw(s.data(), s.size());
    }
    // A labelled section: the reader checks the label, catching a reader/writer mismatch.
    void section(const char* name) { str(name); }
    // The checkpoint as written to a file: the fields, then their checksum.
    std::string bytes() const {
        const std::uint64_t h = checkpoint_checksum(out_.data(), out_.size());
        std::string b = out_;
        b.append(reinterpret_cast<const char*>(&h), sizeof h);
        return b;
    }

private:
    void raw(const void* p, std::size_t n) { out_.append(static_cast<const char*>(p), n); }
    std::string out_;
};

class CheckpointReader {
public:
    // Checks the checksum at once; a damaged or foreign file throws at the first read (so an
    // unused reader of nothing is harmless).
    explicit CheckpointReader(std::string bytes) : in_(std::move(bytes)) {
        std::uint64_t stored = 0;
        if (in_.size() >= sizeof stored) {
            std::memcpy(&stored, in_.data() + in_.size() - sizeof stored, sizeof stored);
            in_.resize(in_.size() - sizeof stored);
            sealed_ = stored == checkpoint_checksum(in_.data(), in_.size());
        }
    }
    template <class T>
    void pod(T& x) {
        static_assert(std::is_trivially_copyable_v<T>);
        raw(&x, sizeof(T));
    }
    template <class T>
    void vec(std::vector<T>& v) {
        static_assert(std::is_trivially_copyable_v<T>);
        std::uint64_t n = 0;
        pod(n);
        if (n > (in_.size() - at_) / (sizeof(T) ? sizeof(T) : 1)) throw CheckpointError("checkpoint truncated");
        v.resize(static_cast<std::size_t>(n));
        raw(v.data(), v.size() * sizeof(T));
    }
    std::string str() {
        std::uint64_t n = 0;
        pod(n);
        if (n > in_.size() - at_) throw CheckpointError("checkpoint truncated");
        std::string s(in_.data() + at_, static_cast<std::size_t>(n));
        at_ += static_cast<std::size_t>(n);
        return s;
    }
    void section(const char* name) {
        const std::string got = str();
        if (got != name)
            throw CheckpointError("checkpoint: expected section '" + std::string(name) + "', found '" + shown(got) + "'");
    }
    bool done() const { return at_ == in_.size(); }
    // After the last section: nothing may follow it.
    void end() {
        section("end");
        if (at_ != in_.size()) throw CheckpointError("checkpoint: bytes after its end");
    }

private:
    // What a message quotes of a label read from the file: one line of at most 40 printable
    // characters (a damaged label can hold newlines, binary bytes or megabytes).
    static std::string shown(const std::string& s) {
        std::string o;
        for (std::size_t k = 0; k < s.size() && k < 40; ++k) {
            const unsigned char c = static_cast<unsigned char>(s[k]);
            if (c >= 0x20 && c < 0x7f) {
                o += static_cast<char>(c);
            } else {
                static const char hex[] = "0123456789abcdef";
                o += "\\x";
                o += hex[c >> 4];
                o += hex[c & 15];
            }
        }
        if (s.size() > 40) o += "... (" + std::to_string(s.size()) + " bytes)";
        return o;
    }
    void raw(void* p, std::size_t n) {
        if (!sealed_)
            throw CheckpointError("checkpoint damaged, cut short or from another version (its checksum does not match)");
        if (n > in_.size() - at_) throw CheckpointError("checkpoint truncated");
        if (n) std::memcpy(p, in_.data() + at_, n);
        at_ += n;
    }
    std::string in_;
    std::size_t at_ = 0;
    bool sealed_ = false;
};

}  // namespace impulse
