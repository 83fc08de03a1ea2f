// Sorts a table.sortable by the column whose header is clicked (numbers by
// their data-v, text otherwise); a second click reverses. Optional: the
// tables read in design order without it.
document.querySelectorAll("table.sortable").forEach(function (table) {
  var heads = table.tHead ? table.tHead.rows[0].cells : [];
  Array.prototype.forEach.call(heads, function (th, col) {
    th.setAttribute("data-sort", th.getAttribute("data-sort") || "t");
    th.addEventListener("click", function () {
      var down = th.getAttribute("aria-sort") === "ascending";
      Array.prototype.forEach.call(heads, function (h) { h.removeAttribute("aria-sort"); });
      th.setAttribute("aria-sort", down ? "descending" : "ascending");
      var body = table.tBodies[0];
      var rows = Array.prototype.slice.call(body.rows);
      var key = function (row) {
        var cell = row.cells[col];
        var v = cell ? cell.getAttribute("data-v") : null;
        if (v !== null) { return v === "" ? Infinity : parseFloat(v); }
        return cell ? cell.textContent : "";
      };
      rows.sort(function (a, b) {
        var x = key(a), y = key(b);
        var c = x === y ? 0 : typeof x === "number" && typeof y === "number" ? x - y : String(x).localeCompare(String(y));
        return down ? -c : c;
      });
      rows.forEach(function (row) { body.appendChild(row); });
    });
  });
});
