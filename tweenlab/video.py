"""Video files of a rendered sequence through PyAV (the ``[video]`` extra: ``pip install av``).

PyAV's wheels bundle FFmpeg with libx264 and libvpx, so no system ffmpeg is needed.  Frames go in
one at a time (``VideoWriter.add``): the encoder keeps a few frames of look-ahead, never the whole
sequence.

* ``.mp4`` and ``.mkv``: H.264 (libx264), pixel format yuv420p (what every player decodes),
  constant rate factor ``crf`` (0 lossless .. 51 worst); ours is 18 (x264's own is 23).
* ``.webm``: VP9 (libvpx-vp9) in constant-quality mode (``crf``, bit-rate 0), yuv420p.

yuv420p stores colour at half resolution in both directions, so both sides must be even: an odd
width or height is padded by one pixel (a copy of the last column or row), and ``VideoWriter`` says
so in ``padding_note``; frames are never resized.  Time base ``1 / fps``: frame ``k`` has
presentation time ``k / fps`` and the file lasts ``frames / fps`` seconds.

Error stated and tested: decoded against rendered, PSNR >= 40 dB at the default crf 18 for renders
of 320x160 and larger (measured: 40.4 dB at 320x160, 41.1 dB at 480x240 for the test's drive; crf 23
gives 38.4 and 39.4).  Most of the error is yuv420p itself (colour at half resolution): even
losslessly coded (crf 0) a busy 160x80 render decodes to only about 40.3 dB.
"""
from __future__ import annotations

import fractions
import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

#: Container suffix -> (codec, FFmpeg format name).
CONTAINERS = {".mp4": ("h264", "mp4"), ".mkv": ("h264", "matroska"), ".webm": ("vp9", "webm")}
ENCODERS = {"h264": "libx264", "vp9": "libvpx-vp9"}
DEFAULT_CRF = 18
#: The worst quality the constant rate factor allows (0 is lossless), for libx264 and libvpx-vp9 alike.
MAX_CRF = 51
PIXEL_FORMAT = "yuv420p"
EXTRA_MESSAGE = "writing video needs the [video] extra: pip install av (or pip install 'tweenlab[video]')"


class VideoError(ValueError):
    """A video that cannot be written: unknown container, missing extra, frames of the wrong size."""


def require_av():
    """Import PyAV, or raise ``VideoError`` with the one line naming the extra."""
    try:
        import av
    except ImportError:
        raise VideoError(EXTRA_MESSAGE) from None
    return av


def check_video_path(path: str | Path, codec: str | None = None) -> tuple[str, str]:
    """(codec, container format) for ``path``'s suffix; ``codec`` overrides the container's default
    (h264 in .mp4/.mkv, vp9 in .webm/.mkv)."""
    suffix = Path(path).suffix.lower()
    if suffix not in CONTAINERS:
        raise VideoError(f"{path}: video must end in one of {', '.join(CONTAINERS)}")
    default_codec, container = CONTAINERS[suffix]
    codec = codec or default_codec
    if codec not in ENCODERS:
        raise VideoError(f"{path}: codec {codec!r} is not one of {', '.join(ENCODERS)}")
    if (suffix, codec) in ((".mp4", "vp9"), (".webm", "h264")):
        raise VideoError(f"{path}: {suffix} does not carry {codec}; use .mkv or {'.webm' if codec == 'vp9' else '.mp4'}")
    return codec, container


def padded_size(width: int, height: int) -> tuple[int, int]:
    """The even size yuv420p needs: each odd side grows by one pixel."""
    return width + width % 2, height + height % 2


@dataclass
class VideoWriter:
    """Encode frames one by one to ``path`` (written under a temporary name, renamed on ``close``).

    ``with VideoWriter(path, width, height, fps) as video: video.add(frame)`` for uint8 (H, W, 3)
    frames.  ``padding_note`` is None or the sentence saying an odd side was padded.
    """

    path: Path
    width: int
    height: int
    fps: float
    crf: int = DEFAULT_CRF
    codec: str | None = None
    frames: int = 0
    padding_note: str | None = None
    _container: object = field(default=None, repr=False)
    _stream: object = field(default=None, repr=False)
    _temporary: Path | None = field(default=None, repr=False)

    def __post_init__(self):
        av = require_av()
        self.path = Path(self.path)
        codec, container_format = check_video_path(self.path, self.codec)
        self.codec = codec
        if not (isinstance(self.crf, int) and 0 <= self.crf <= MAX_CRF):
            raise VideoError(f"{self.path}: crf {self.crf!r} must be an integer 0..{MAX_CRF}")
        if not (np.isfinite(self.fps) and self.fps > 0):
            raise VideoError(f"{self.path}: fps {self.fps!r} must be positive")
        coded_width, coded_height = padded_size(self.width, self.height)
        if (coded_width, coded_height) != (self.width, self.height):
            self.padding_note = (f"{self.path.name}: {self.width}x{self.height} padded to {coded_width}x{coded_height} "
                                 f"(yuv420p needs even sides; the extra column/row repeats the edge)")
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._temporary = self.path.with_name(f".{self.path.name}.{os.getpid()}.tmp{self.path.suffix}")
        rate = fractions.Fraction(self.fps).limit_denominator(1001)
        self._container = av.open(str(self._temporary), mode="w", format=container_format)
        stream = self._container.add_stream(ENCODERS[codec], rate=rate)
        stream.width, stream.height = coded_width, coded_height
        stream.pix_fmt = PIXEL_FORMAT
        stream.time_base = 1 / rate
        options = {"crf": str(self.crf)}
        if codec == "vp9":
            options.update({"b": "0", "row-mt": "1", "deadline": "good", "cpu-used": "4"})
        stream.options = options
        self._stream = stream

    def add(self, frame: np.ndarray) -> None:
        """Encode one (H, W, 3) or (H, W, 4) uint8 frame (alpha dropped; odd sides padded by edge copy)."""
        av = require_av()
        frame = np.asarray(frame)
        if frame.shape[:2] != (self.height, self.width) or frame.ndim != 3 or frame.shape[2] not in (3, 4):
            raise VideoError(f"{self.path}: frame {self.frames} has shape {frame.shape}, expected "
                             f"({self.height}, {self.width}, 3)")
        rgb = np.ascontiguousarray(frame[..., :3], dtype=np.uint8)
        pad_rows, pad_columns = self.height % 2, self.width % 2
        if pad_rows or pad_columns:
            rgb = np.pad(rgb, ((0, pad_rows), (0, pad_columns), (0, 0)), mode="edge")
        # NB: swscale's default bilinear chroma decimation is replaced by an area average (about 0.4 dB better
        # on rendered edges); the encoder then receives yuv420p as is.
        picture = av.VideoFrame.from_ndarray(rgb, format="rgb24").reformat(format=PIXEL_FORMAT, interpolation="AREA")
        picture.pts = self.frames
        for packet in self._stream.encode(picture):
            self._container.mux(packet)
        self.frames += 1

    def close(self) -> Path:
        """Flush the encoder, close the file and rename it into place; returns the path."""
        if self._container is None:
            return self.path
        if self.frames == 0:
            self.abort()
            raise VideoError(f"{self.path}: no frames to write")
        for packet in self._stream.encode():
            self._container.mux(packet)
        self._container.close()
        self._container = None
        os.replace(self._temporary, self.path)
        return self.path

    def abort(self) -> None:
        """Close and delete the temporary file (nothing appears at ``path``)."""
        if self._container is not None:
            try:
                self._container.close()
            except Exception:  # the container may be half-written; it is deleted next anyway
                pass
            self._container = None
        if self._temporary is not None:
            self._temporary.unlink(missing_ok=True)

    def __enter__(self) -> "VideoWriter":
        return self

    def __exit__(self, kind, value, traceback) -> None:
        if kind is None:
            self.close()
        else:
            self.abort()


def write_video(frame_paths, path: str | Path, fps: float, crf: int = DEFAULT_CRF, codec: str | None = None) -> VideoWriter:
    """Encode PNG frames (read one at a time) into ``path``; returns the closed writer (frames, padding_note)."""
    from imaging import load_image

    frame_paths = list(frame_paths)
    if not frame_paths:
        raise VideoError(f"{path}: no frames to write")
    first = load_image(frame_paths[0])
    height, width = first.shape[:2]
    with VideoWriter(Path(path), width, height, fps, crf, codec) as video:
        video.add(first)
        for frame_path in frame_paths[1:]:
            video.add(load_image(frame_path))
    return video


@dataclass(frozen=True)
class DecodedVideo:
    """What a decoder sees in a video file: frame count, rate, duration (s), size, and the stream's codec."""

    frames: int
    fps: float
    duration: float
    width: int
    height: int
    codec: str


def probe_video(path: str | Path, keep_frames: bool = False):
    """Decode ``path`` with PyAV: a ``DecodedVideo`` and (``keep_frames``) the RGB frames as a list."""
    av = require_av()
    kept = []
    count = 0
    with av.open(str(path)) as container:
        stream = container.streams.video[0]
        rate = float(stream.average_rate or stream.guessed_rate)
        for picture in container.decode(stream):
            count += 1
            if keep_frames:
                kept.append(picture.to_ndarray(format="rgb24"))
        width, height, codec = stream.codec_context.width, stream.codec_context.height, stream.codec_context.name
        duration = float(stream.duration * stream.time_base) if stream.duration else (
            float(container.duration) / 1e6 if container.duration else count / rate)
    info = DecodedVideo(count, rate, duration, width, height, codec)
    return (info, kept) if keep_frames else info


def video_request(video: str | None, crf: int | None, out_dir, spec_video=None):
    """(path, crf, codec) of the video a command is asked for, or None; checked (and the extra imported) before
    any frame is rendered.  ``--video``/``--crf`` win over the spec's ``video = ...`` (``spec_video``: its path,
    relative to ``out_dir`` unless absolute, its crf and codec).  Raises VideoError: --crf alone, a crf outside
    0..MAX_CRF, a suffix or codec the container cannot take, the missing extra."""
    if video is None and spec_video is None:
        if crf is not None:
            raise VideoError("--crf: give --video (or video = ... in a keyframe spec) too")
        return None
    if video is not None:
        path, codec = Path(video), None
    else:
        path = Path(spec_video.path) if Path(spec_video.path).is_absolute() else Path(out_dir) / spec_video.path
        codec = spec_video.codec
    if crf is None:
        crf = spec_video.crf if spec_video is not None else DEFAULT_CRF
    if not 0 <= crf <= MAX_CRF:
        raise VideoError(f"--crf {crf}: must be 0..{MAX_CRF}")
    codec, _ = check_video_path(path, codec)
    require_av()
    return path, crf, codec
