#pragma once
/// @file video.hpp
/// Animations of a run (`searchsim run --video`): a GIF written with giflib (always) and an MP4
/// encoded by ffmpeg when it is on the PATH, from square RGB frames of one size (FrameRenderer).
/// Both go to temporary names beside their paths and are renamed into place by finish(): an
/// interrupted or failed run leaves no partial file.

#include <csignal>
#include <cstdint>
#include <optional>
#include <string>
#include <sys/types.h>
#include <vector>

struct GifFileType;

namespace searchsim {

/// Playback rate of the animations, frames per second. A frame every 5 steps of 1 s then shows
/// 50 s of flight a second: a 500 s run plays in 10 s.
inline constexpr int kVideoFramesPerSecond = 10;
/// Steps between two frames of a run's animation (and the last step gets one).
inline constexpr int kVideoStepsPerFrame = 5;
/// Side of the animation's square frames, pixels: the 800 px pictures downscaled, to keep a 100
/// frame GIF near a few MB; even, as the MP4's 4:2:0 chroma needs.
inline constexpr int kVideoSidePx = 480;
/// How long the GIF holds its last frame (the end of the run), hundredths of a second.
inline constexpr int kGifFinalHold_cs = 200;

/// The full path of `program` in the first directory of $PATH that holds it as an executable
/// file; nullopt when none does (or $PATH is unset).
std::optional<std::string> find_program(const std::string& program);

/// Writes one run's animation, frame by frame.
class VideoWriter {
 public:
  /// @param gif_path the GIF (always written)
  /// @param ffmpeg path of the ffmpeg executable, "" for no MP4
  /// @param mp4_path the MP4 (used only with ffmpeg)
  /// @param side_px frame side, pixels (even: the MP4 is 4:2:0)
  /// @param frames_per_s playback rate (1..100)
  /// @throws diffeomap::Error naming gif_path when the GIF cannot be created
  VideoWriter(std::string gif_path, std::string ffmpeg, std::string mp4_path, int side_px,
              int frames_per_s = kVideoFramesPerSecond);
  VideoWriter(const VideoWriter&) = delete;
  VideoWriter& operator=(const VideoWriter&) = delete;
  /// Removes the temporaries of a writer that was not finished.
  ~VideoWriter();

  /// Appends a frame: side_px² RGB triples, row-major from the top.
  /// @throws diffeomap::Error naming the GIF when it cannot be written (an MP4 failure is only
  /// reported by finish())
  void add(const std::vector<std::uint8_t>& rgb);

  /// What finish() wrote.
  struct Written {
    int frames = 0;      ///< frames in the GIF (and the MP4)
    bool mp4 = false;    ///< true when the MP4 was written
    std::string note;    ///< why no MP4 was written when ffmpeg was asked for ("" otherwise)
  };
  /// Closes both files and renames them into place (the MP4 only when ffmpeg succeeded).
  /// @throws diffeomap::Error naming the GIF when it cannot be completed
  Written finish();

 private:
  void put_gif_frame(const std::vector<std::uint8_t>& rgb, int delay_cs);
  void stop_ffmpeg(bool keep);
  void fail_gif(const char* what);

  std::string gif_path_, gif_tmp_, mp4_path_, mp4_tmp_;
  int side_px_;
  int frame_delay_cs_;
  GifFileType* gif_ = nullptr;
  std::vector<std::uint8_t> pending_;  // the newest frame, written once the next one (or the end) comes
  int frames_ = 0;
  pid_t ffmpeg_pid_ = -1;
  int ffmpeg_fd_ = -1;     // write end of ffmpeg's stdin
  bool ffmpeg_broken_ = false;
  void (*old_sigpipe_)(int) = SIG_DFL;
};

}  // namespace searchsim
