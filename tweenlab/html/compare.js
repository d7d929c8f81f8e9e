// The compare page: per crop, a before/after divider between any two of the original, the low-res input and each
// method (its picture, difference map or SSIM map), with zoom. The choices come from #page-data (built from results.json).
(function () {
  var page = tweenlab.data("page-data");
  var crops = {};
  page.crops.forEach(function (crop) { crops[crop.id] = crop; });

  document.querySelectorAll(".pair").forEach(function (pair) {
    var crop = crops[pair.getAttribute("data-crop")];
    var width = Number(pair.getAttribute("data-width"));
    var where = pair.getAttribute("data-where");
    var box = pair.querySelector(".divider");
    var viewer = pair.querySelector(".viewer");
    var before = box.querySelector("img.before");
    var after = box.querySelector("img.after");
    var left = pair.querySelector("select.left");
    var right = pair.querySelector("select.right");
    var view = pair.querySelector("select.view");
    var zoom = pair.querySelector("select.zoom");
    var split = pair.querySelector("input.split");

    // What one side shows: the chosen view when the option has it (a method), else its picture.
    function side(select) {
      var option = crop.options[Number(select.value)];
      var shown = option.src[view.value] !== undefined ? view.value : "crop";
      var label = option.label + (shown === "crop" ? "" : ", " + page.views[shown]);
      var caption = option.caption + (shown === "crop" ? "" : ", its " + page.views[shown]);
      return {src: option.src[shown], label: label, caption: caption};
    }

    function show() {
      var a = side(left), b = side(right);
      if (before.getAttribute("src") !== a.src) before.setAttribute("src", a.src);
      if (after.getAttribute("src") !== b.src) after.setAttribute("src", b.src);
      before.alt = a.caption + ", " + where + "; left of the divider";
      after.alt = b.caption + ", the same crop; right of the divider";
      box.querySelector(".side.left").textContent = a.label;
      box.querySelector(".side.right").textContent = b.label;
      var size = width * Number(zoom.value) + "px";
      box.style.width = size;
      viewer.style.width = size;
      before.style.width = size;
      box.style.setProperty("--split", split.value + "%");
    }

    function drag(event) {
      var rect = box.getBoundingClientRect();
      var percent = Math.round((event.clientX - rect.left) / rect.width * 100);
      split.value = Math.max(0, Math.min(100, percent));
      show();
    }

    box.addEventListener("pointerdown", function (event) {
      box.setPointerCapture(event.pointerId);
      drag(event);
    });
    box.addEventListener("pointermove", function (event) {
      if (box.hasPointerCapture(event.pointerId)) drag(event);
    });
    [left, right, view, zoom].forEach(function (control) { control.addEventListener("change", show); });
    split.addEventListener("input", show);
    show();
  });
})();
