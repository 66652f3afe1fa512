// Animations of a run: GIF with giflib, MP4 through ffmpeg (see video.hpp).
#include "video.hpp"

#include <gif_lib.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <fcntl.h>
#include <signal.h>
#include <filesystem>
#include <spawn.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include "diffeomap/error.hpp"

extern char** environ;

namespace searchsim {

namespace fs = std::filesystem;

namespace {

/// A temporary name beside `path` that keeps its extension (ffmpeg and viewers go by it).
std::string temporary_beside(const std::string& path) {
  const fs::path p(path);
  return (p.parent_path() / (p.stem().string() + ".tmp" + std::to_string(::getpid()) + p.extension().string()))
      .string();
}

void remove_quietly(const std::string& path) {
  std::error_code ec;
  fs::remove(path, ec);
}

}  // namespace

std::optional<std::string> find_program(const std::string& program) {
  const char* path = std::getenv("PATH");
  if (!path) return std::nullopt;
  std::string dirs(path);
  size_t start = 0;
  while (start <= dirs.size()) {
    const size_t end = std::min(dirs.find(':', start), dirs.size());
    const std::string dir = dirs.substr(start, end - start);
    start = end + 1;
    if (dir.empty()) continue;  // an empty entry would mean the working directory: not searched
    const std::string candidate = (fs::path(dir) / program).string();
    struct stat st {};
    if (::stat(candidate.c_str(), &st) == 0 && S_ISREG(st.st_mode) && ::access(candidate.c_str(), X_OK) == 0)
      return candidate;
  }
  return std::nullopt;
}

VideoWriter::VideoWriter(std::string gif_path, std::string ffmpeg, std::string mp4_path, int side_px,
                         int frames_per_s)
    : gif_path_(std::move(gif_path)), mp4_path_(std::move(mp4_path)), side_px_(side_px) {
  DIFFEOMAP_ASSERT(side_px > 0 && side_px % 2 == 0, "frame side must be positive and even");
  DIFFEOMAP_ASSERT(frames_per_s >= 1 && frames_per_s <= 100, "frames per second out of range");
  frame_delay_cs_ = 100 / frames_per_s;
  gif_tmp_ = temporary_beside(gif_path_);
  // Opened here rather than by EGifOpenFileName, which creates the file private (0600): the GIF
  // gets the permissions of the other outputs (0666 less the umask).
  const int fd = ::open(gif_tmp_.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0666);
  if (fd < 0) throw diffeomap::Error(gif_path_ + ": cannot create the GIF (" + std::strerror(errno) + ")");
  int error = 0;
  gif_ = EGifOpenFileHandle(fd, &error);  // owns fd from here
  if (!gif_) {
    ::close(fd);
    remove_quietly(gif_tmp_);
    throw diffeomap::Error(gif_path_ + ": cannot create the GIF (" + GifErrorString(error) + ")");
  }
  EGifSetGifVersion(gif_, true);  // GIF89a: frame delays and looping
  if (EGifPutScreenDesc(gif_, side_px_, side_px_, 8, 0, nullptr) == GIF_ERROR) fail_gif("screen descriptor");
  // The NETSCAPE2.0 application block: loop for ever (count 0).
  static const char kNetscape[] = "NETSCAPE2.0";
  unsigned char loop[3] = {1, 0, 0};
  if (EGifPutExtensionLeader(gif_, APPLICATION_EXT_FUNC_CODE) == GIF_ERROR ||
      EGifPutExtensionBlock(gif_, 11, kNetscape) == GIF_ERROR || EGifPutExtensionBlock(gif_, 3, loop) == GIF_ERROR ||
      EGifPutExtensionTrailer(gif_) == GIF_ERROR)
    fail_gif("loop extension");

  if (ffmpeg.empty()) return;
  mp4_tmp_ = temporary_beside(mp4_path_);
  int fds[2];
  if (::pipe2(fds, O_CLOEXEC) != 0) {  // ffmpeg gets the read end as stdin only
    ffmpeg_broken_ = true;
    return;
  }
  const std::string size = std::to_string(side_px_) + "x" + std::to_string(side_px_);
  const std::string rate = std::to_string(frames_per_s);
  // Raw RGB frames on stdin; H.264 (ffmpeg's default for MP4 when it has it) in 4:2:0, which
  // every player reads; the index up front so that browsers start playing at once.
  std::vector<std::string> args{ffmpeg,  "-hide_banner", "-loglevel", "error", "-y", "-f", "rawvideo",
                                "-pix_fmt", "rgb24", "-s", size, "-framerate", rate, "-i", "-", "-an",
                                "-pix_fmt", "yuv420p", "-movflags", "+faststart", "-f", "mp4", mp4_tmp_};
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_adddup2(&fa, fds[0], 0);
  posix_spawn_file_actions_addclose(&fa, fds[0]);
  posix_spawn_file_actions_addclose(&fa, fds[1]);
  posix_spawn_file_actions_addopen(&fa, 1, "/dev/null", O_WRONLY, 0);
  const int rc = posix_spawn(&ffmpeg_pid_, ffmpeg.c_str(), &fa, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&fa);
  ::close(fds[0]);
  if (rc != 0) {
    ::close(fds[1]);
    ffmpeg_pid_ = -1;
    ffmpeg_broken_ = true;
    return;
  }
  ffmpeg_fd_ = fds[1];
  // A dying ffmpeg must not kill searchsim with SIGPIPE: its write then fails with EPIPE instead.
  old_sigpipe_ = std::signal(SIGPIPE, SIG_IGN);
}

VideoWriter::~VideoWriter() {
  if (gif_) {
    int error = 0;
    EGifCloseFile(gif_, &error);
    gif_ = nullptr;
    remove_quietly(gif_tmp_);
  }
  stop_ffmpeg(false);
}

void VideoWriter::fail_gif(const char* what) {
  const std::string why = GifErrorString(gif_->Error);
  int error = 0;
  EGifCloseFile(gif_, &error);
  gif_ = nullptr;
  remove_quietly(gif_tmp_);
  stop_ffmpeg(false);
  throw diffeomap::Error(gif_path_ + ": cannot write the GIF (" + what + ": " + why + ")");
}

void VideoWriter::put_gif_frame(const std::vector<std::uint8_t>& rgb, int delay_cs) {
  GraphicsControlBlock gcb{};
  gcb.DisposalMode = DISPOSE_DO_NOT;
  gcb.UserInputFlag = false;
  gcb.DelayTime = delay_cs;
  gcb.TransparentColor = NO_TRANSPARENT_COLOR;
  GifByteType ext[4];
  const size_t ext_len = EGifGCBToExtension(&gcb, ext);
  if (EGifPutExtension(gif_, GRAPHICS_EXT_FUNC_CODE, static_cast<int>(ext_len), ext) == GIF_ERROR)
    fail_gif("frame delay");
  // giflib's median-cut quantizer: a 256-colour palette per frame (the probability ramp changes
  // with the map's maximum, so one palette for the whole run would band).
  const size_t n = size_t(side_px_) * side_px_;
  std::vector<GifByteType> r(n), g(n), b(n), index(n);
  for (size_t i = 0; i < n; ++i) {
    r[i] = rgb[3 * i];
    g[i] = rgb[3 * i + 1];
    b[i] = rgb[3 * i + 2];
  }
  ColorMapObject* palette = GifMakeMapObject(256, nullptr);
  if (!palette) fail_gif("palette");
  int colours = 256;
  if (GifQuantizeBuffer(side_px_, side_px_, &colours, r.data(), g.data(), b.data(), index.data(), palette->Colors) ==
      GIF_ERROR) {
    GifFreeMapObject(palette);
    fail_gif("quantization");
  }
  const bool ok = EGifPutImageDesc(gif_, 0, 0, side_px_, side_px_, false, palette) != GIF_ERROR &&
                  EGifPutLine(gif_, index.data(), static_cast<int>(n)) != GIF_ERROR;
  GifFreeMapObject(palette);
  if (!ok) fail_gif("image");
  ++frames_;
}

void VideoWriter::add(const std::vector<std::uint8_t>& rgb) {
  DIFFEOMAP_ASSERT(gif_ != nullptr, "the video is finished");
  DIFFEOMAP_ASSERT(rgb.size() == size_t(side_px_) * side_px_ * 3, "frame of the wrong size");
  if (!pending_.empty()) put_gif_frame(pending_, frame_delay_cs_);
  pending_ = rgb;
  if (ffmpeg_fd_ >= 0 && !ffmpeg_broken_) {
    size_t done = 0;
    while (done < rgb.size()) {
      const ssize_t w = ::write(ffmpeg_fd_, rgb.data() + done, rgb.size() - done);
      if (w < 0 && errno == EINTR) continue;
      if (w <= 0) {
        ffmpeg_broken_ = true;
        break;
      }
      done += static_cast<size_t>(w);
    }
  }
}

void VideoWriter::stop_ffmpeg(bool keep) {
  if (ffmpeg_fd_ >= 0) {
    ::close(ffmpeg_fd_);
    ffmpeg_fd_ = -1;
    std::signal(SIGPIPE, old_sigpipe_);
  }
  if (ffmpeg_pid_ > 0) {
    // On an error path there is no point in waiting for ffmpeg to encode every frame.
    if (!keep) ::kill(ffmpeg_pid_, SIGTERM);
    int status = 0;
    pid_t waited;
    while ((waited = ::waitpid(ffmpeg_pid_, &status, 0)) < 0 && errno == EINTR) {
    }
    ffmpeg_pid_ = -1;
    if (waited < 0 || !WIFEXITED(status) || WEXITSTATUS(status) != 0) ffmpeg_broken_ = true;
  }
  if (!mp4_tmp_.empty() && (!keep || ffmpeg_broken_)) remove_quietly(mp4_tmp_);
}

VideoWriter::Written VideoWriter::finish() {
  DIFFEOMAP_ASSERT(gif_ != nullptr, "the video is finished");
  Written out;
  if (!pending_.empty()) put_gif_frame(pending_, kGifFinalHold_cs);
  pending_.clear();
  int error = 0;
  if (EGifCloseFile(gif_, &error) == GIF_ERROR) {
    gif_ = nullptr;
    remove_quietly(gif_tmp_);
    stop_ffmpeg(false);
    throw diffeomap::Error(gif_path_ + ": cannot write the GIF (" + GifErrorString(error) + ")");
  }
  gif_ = nullptr;
  std::error_code ec;
  fs::rename(gif_tmp_, gif_path_, ec);
  if (ec) {
    remove_quietly(gif_tmp_);
    stop_ffmpeg(false);
    throw diffeomap::Error(gif_path_ + ": cannot rename temporary file into place");
  }
  out.frames = frames_;
  if (!mp4_tmp_.empty()) {
    stop_ffmpeg(true);
    if (!ffmpeg_broken_) {
      fs::rename(mp4_tmp_, mp4_path_, ec);
      if (ec) remove_quietly(mp4_tmp_);
      out.mp4 = !ec;
    }
    if (!out.mp4) out.note = "ffmpeg failed: no MP4 written (" + mp4_path_ + ")";
  }
  return out;
}

}  // namespace searchsim
