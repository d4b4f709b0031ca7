// What both codecs share (codec.h): the channel plan and the checked file
// sink. Compiled into ibl::io and into the OpenImageIO plugin; stateless.
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>

#include "codec.h"

namespace ibl::detail {

std::string oneLine(std::string s) {
    for (char& c : s)
        if (c == '\n' || c == '\r') c = ' ';
    while (!s.empty() && s.back() == ' ') s.pop_back();
    constexpr std::size_t kMax = 300;
    if (s.size() > kMax) s = s.substr(0, kMax) + "...";
    return s.empty() ? std::string("unknown error") : s;
}

Error fileError(const std::string& path, const std::string& problem) { return makeError(path + ": " + oneLine(problem)); }

std::string lowerCase(std::string s) {
    std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return std::tolower(c); });
    return s;
}

namespace {

// Index of the channel called `name` (case-insensitive); failing that, of a
// layer channel "<layer>.name" (first layer wins).
int findChannel(const std::vector<std::string>& names, const std::string& name) {
    for (std::size_t c = 0; c < names.size(); ++c)
        if (lowerCase(names[c]) == name) return static_cast<int>(c);
    for (std::size_t c = 0; c < names.size(); ++c) {
        const std::string n = lowerCase(names[c]);
        if (n.size() > name.size() && n.ends_with(name) && n[n.size() - name.size() - 1] == '.')
            return static_cast<int>(c);
    }
    return -1;
}

}  // namespace

Result<ChannelPlan> planChannels(const std::string& path, const std::vector<std::string>& names, int alphaHint) {
    ChannelPlan plan;
    const int r = findChannel(names, "r"), g = findChannel(names, "g"), b = findChannel(names, "b");
    plan.alpha = alphaHint >= 0 ? alphaHint : findChannel(names, "a");
    if (plan.alpha < 0) plan.alpha = findChannel(names, "alpha");
    const int count = static_cast<int>(names.size());
    if (r >= 0 && g >= 0 && b >= 0) {
        plan.rgb = {r, g, b};
    } else if (const int y = findChannel(names, "y"); y >= 0) {
        plan.rgb = {y, y, y};
    } else if (count == 1 || (count == 2 && plan.alpha >= 0)) {
        // One channel of any name is grey; two are grey + alpha only when
        // one of them is the alpha (a pair like R, G is refused below rather
        // than read as grey with G taken for alpha).
        const int grey = count == 2 && plan.alpha == 0 ? 1 : 0;
        plan.rgb = {grey, grey, grey};
    } else {
        std::string list;
        for (int c = 0; c < count; ++c) list += (c ? ", " : "") + names[c];
        return fileError(path, "no R, G, B or Y channels (channels: " + list +
                         "); one channel is read as grey, two as grey + alpha (A)");
    }
    if (plan.alpha == plan.rgb[0]) plan.alpha = -1;
    return plan;
}

Status checkPart(const std::string& path, int part, int count) {
    if (part < 0) return makeError(path + ": part " + std::to_string(part) + " does not exist (parts count from 0)");
    if (part >= count)
        return makeError(path + ": has " + std::to_string(count) + (count == 1 ? " part" : " parts") + " (0.." +
                         std::to_string(count - 1) + "), no part " + std::to_string(part));
    return okStatus();
}

bool CheckedFd::pwrite(const void* buf, std::size_t size, std::uint64_t offset) {
    const char* p = static_cast<const char*>(buf);
    std::size_t done = 0;
    while (done < size) {
        const ssize_t w = ::pwrite(fd_, p + done, size - done, static_cast<off_t>(offset + done));
        if (w < 0 && errno == EINTR) continue;
        if (w <= 0) {
            if (errno_ == 0) errno_ = w < 0 ? errno : EIO;
            break;
        }
        done += static_cast<std::size_t>(w);
    }
    end_ = std::max(end_, offset + done);
    return done == size;
}

std::size_t CheckedFd::pread(void* buf, std::size_t size, std::uint64_t offset) const {
    const ssize_t r = ::pread(fd_, buf, size, static_cast<off_t>(offset));
    return r < 0 ? 0 : static_cast<std::size_t>(r);
}

std::uint64_t CheckedFd::fileSize() const {
    struct stat st {};
    return ::fstat(fd_, &st) == 0 ? static_cast<std::uint64_t>(st.st_size) : 0;
}

}  // namespace ibl::detail
