(function () {
  function mark() {
    document.querySelectorAll('table').forEach(function (t) {
      if (t.scrollWidth > t.clientWidth + 1) {
        t.setAttribute('tabindex', '0');
        if (!t.hasAttribute('aria-label')) t.setAttribute('aria-label', 'table, scrolls sideways');
      } else if (t.getAttribute('aria-label') === 'table, scrolls sideways') {
        t.removeAttribute('tabindex'); t.removeAttribute('aria-label');
      }
    });
  }
  document.addEventListener('DOMContentLoaded', mark);
  window.addEventListener('resize', mark);
})();
