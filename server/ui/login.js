// Login page: carries ?next= into the form and says so when the last token was wrong.
'use strict';
(() => {
  const params = new URLSearchParams(location.search);
  const next = params.get('next');
  if (next) document.getElementById('next').value = next;
  if (params.get('error')) {
    const box = document.getElementById('login-error');
    const msg = document.createElement('div');
    msg.className = 'state error';
    msg.setAttribute('role', 'alert');
    msg.textContent = 'That token is not the one qpriod was started with.';
    box.append(msg);
  }
})();
