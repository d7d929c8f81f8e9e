// tweenlab report pages, shared: the embedded data, results.json numbers, sortable tables.
"use strict";
var tweenlab = window.tweenlab = window.tweenlab || {};

// The JSON a page embeds in <script type="application/json" id="...">.
tweenlab.data = function (id) {
  var element = document.getElementById(id);
  return element ? JSON.parse(element.textContent) : null;
};

// results.json writes infinity as "inf" (JSON has none) and NaN as null.
tweenlab.number = function (value) {
  if (value === "inf" || value === "Infinity") return Infinity;
  if (value === "-inf" || value === "-Infinity") return -Infinity;
  if (value === null || value === undefined || value === "") return NaN;
  return Number(value);
};

tweenlab.format = function (value, digits) {
  var number = tweenlab.number(value);
  if (number === Infinity) return "inf";
  if (number === -Infinity) return "-inf";
  if (isNaN(number)) return "-";
  return number.toFixed(digits);
};

// Keys that belong to a form control when it has the focus.
tweenlab.typing = function (event) {
  var target = event.target;
  if (event.altKey || event.ctrlKey || event.metaKey) return true;
  if (!target || !target.tagName) return false;
  var tag = target.tagName.toLowerCase();
  return tag === "input" && target.type !== "checkbox" || tag === "select" || tag === "textarea";
};

// Every table.sortable: a header button sorts the rows by its column (numbers by value, else text).
tweenlab.sortable = function (table) {
  var headers = table.tHead.rows[0].cells;
  Array.prototype.forEach.call(headers, function (header, column) {
    var button = header.querySelector("button.sort");
    if (!button) return;
    button.addEventListener("click", function () {
      var ascending = header.getAttribute("aria-sort") !== "ascending";
      var body = table.tBodies[0];
      var rows = Array.prototype.slice.call(body.rows);
      var keys = rows.map(function (row) { return row.cells[column].getAttribute("data-sort"); });
      var numeric = keys.every(function (key) { return key === "" || !isNaN(tweenlab.number(key)); });
      var order = rows.map(function (row, index) { return index; });
      order.sort(function (a, b) {
        var x = keys[a], y = keys[b], result;
        if (numeric) {
          x = tweenlab.number(x); y = tweenlab.number(y);
          if (isNaN(x) || isNaN(y)) return isNaN(x) - isNaN(y);  // blanks last either way
          result = x < y ? -1 : x > y ? 1 : 0;
        } else {
          result = x.localeCompare(y);
        }
        return (ascending ? result : -result) || a - b;
      });
      order.forEach(function (index) { body.appendChild(rows[index]); });
      Array.prototype.forEach.call(headers, function (other) { other.removeAttribute("aria-sort"); });
      header.setAttribute("aria-sort", ascending ? "ascending" : "descending");
    });
  });
};

document.querySelectorAll("table.sortable").forEach(tweenlab.sortable);
