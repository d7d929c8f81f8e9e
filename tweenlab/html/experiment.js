// The experiment page's frame scrubber: slider and arrow keys, flicker against the reference, difference view.
(function () {
  var results = tweenlab.data("results");
  var page = tweenlab.data("page-data");
  var settings = results.settings;
  var count = settings.frame_times.length;
  var slider = document.getElementById("frame");
  var label = document.getElementById("frame-label");
  var flicker = document.getElementById("flicker");
  var difference = document.getElementById("difference");
  var section = document.getElementById("scrubber");
  var tiles = Array.prototype.slice.call(document.querySelectorAll("#scrubber .tile"));
  var state = { frame: Number(slider.value), phase: "method", timer: null };
  section.style.setProperty("--gain", page.difference_gain);
  document.querySelectorAll(".closeup.difference").forEach(function (box) {
    box.style.setProperty("--gain", page.difference_gain);
  });

  // Per method, frame index -> its measurements (keys have none: every method passes through them or not).
  var measured = {};
  Object.keys(results.methods).forEach(function (name) {
    measured[name] = {};
    results.methods[name].frames.forEach(function (frame) { measured[name][frame.index] = frame; });
  });

  function title(name) { return name === "reference" ? "reference (exact pose)" : name; }

  function show() {
    var index = state.frame;
    var t = settings.frame_times[index];
    var kind = settings.is_key[index] ? "key" : "in-between";
    var diff = difference.checked;
    label.textContent = "frame " + index + " of " + (count - 1) + ", t = " + t + " (" + kind + ")";
    section.classList.toggle("show-difference", diff);
    tiles.forEach(function (tile) {
      var name = tile.getAttribute("data-method");
      var over = tile.querySelector("img.over");
      var under = tile.querySelector("img.under");
      var measure = tile.querySelector(".measure");
      var showing = name !== "reference" && state.phase === "reference" && !diff ? "reference" : name;
      var source = page.images[showing][index];
      if (over.getAttribute("src") !== source) over.setAttribute("src", source);
      if (under) {
        under.setAttribute("src", page.images.reference[index]);
        under.alt = "reference (exact pose), frame " + index + ", under the difference";
      }
      tile.setAttribute("data-showing", showing);
      if (diff && name !== "reference") {
        over.alt = "|" + name + " - reference| at frame " + index + " (t = " + t + "), brightened " +
          page.difference_gain + " times: black where equal";
      } else if (showing !== name) {
        over.alt = "reference (exact pose) shown in place of " + name + " (flicker), frame " + index + ", t = " + t;
      } else {
        over.alt = title(name) + ": frame " + index + ", t = " + t;
      }
      if (measure) {
        var frame = measured[name] && measured[name][index];
        measure.textContent = name === "reference" ? (settings.is_key[index] ? "key" : "") :
          frame ? "PSNR " + tweenlab.format(frame.psnr, 2) + " dB, SSIM " + tweenlab.format(frame.ssim, 4) :
          "key (not scored)";
      }
    });
  }

  function go(index) {
    state.frame = Math.max(0, Math.min(count - 1, index));
    slider.value = state.frame;
    show();
  }

  function setFlicker(on) {
    flicker.checked = on;
    clearInterval(state.timer);
    state.timer = null;
    state.phase = "method";
    if (on) {
      state.timer = setInterval(function () {
        state.phase = state.phase === "method" ? "reference" : "method";
        show();
      }, 500);
    }
    show();
  }

  slider.addEventListener("input", function () { go(Number(slider.value)); });
  document.getElementById("previous").addEventListener("click", function () { go(state.frame - 1); });
  document.getElementById("next").addEventListener("click", function () { go(state.frame + 1); });
  flicker.addEventListener("change", function () { setFlicker(flicker.checked); });
  difference.addEventListener("change", show);
  document.addEventListener("keydown", function (event) {
    if (tweenlab.typing(event) && event.target !== slider) return;
    var handled = true;
    if (event.key === "ArrowLeft" || event.key === "ArrowDown") go(state.frame - 1);
    else if (event.key === "ArrowRight" || event.key === "ArrowUp") go(state.frame + 1);
    else if (event.key === "Home") go(0);
    else if (event.key === "End") go(count - 1);
    else if (event.key === "f") setFlicker(!flicker.checked);
    else if (event.key === "d") { difference.checked = !difference.checked; show(); }
    else handled = false;
    if (handled) event.preventDefault();
  });
  // Fetch every frame once, so scrubbing and flickering never wait for a file.
  var cache = [];
  Object.keys(page.images).forEach(function (name) {
    page.images[name].forEach(function (source) { var image = new Image(); image.src = source; cache.push(image); });
  });
  tweenlab.scrubber = { go: go, state: state, cache: cache };
  show();
})();
