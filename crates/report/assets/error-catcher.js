window.__armdynErrors = [];
window.__armdynReport = function (msg) {
  window.__armdynErrors.push(msg);
  document.documentElement.setAttribute('data-js-error', 'yes');
  var el = document.getElementById('js-errors');
  if (el) { el.hidden = false; el.textContent = window.__armdynErrors.join('\n'); }
};
window.addEventListener('error', function (e) {
  var where = e.filename ? ' at ' + String(e.filename).slice(0, 80) + ':' + e.lineno : '';
  window.__armdynReport('JavaScript error: ' + (e.message || 'resource failed to load') + where);
}, true);
window.addEventListener('unhandledrejection', function (e) {
  window.__armdynReport('Unhandled promise rejection: ' + (e.reason && e.reason.message ? e.reason.message : e.reason));
});
document.addEventListener('DOMContentLoaded', function () {
  if (window.__armdynErrors.length) { window.__armdynReport('(errors before the page loaded)'); }
});
