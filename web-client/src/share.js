// Joining a class: the share dialog shows the observer URL (this page's address without its
// query, so never the control token) as text, a copy button and a QR code, and the projector's
// URL (`?presenter`). The QR encoder (qrcode-generator) loads on first open, not with the page.

import { el } from './dom.js';

function observerUrl() {
  return `${location.origin}${location.pathname}`;
}

export class ShareDialog {
  constructor() {
    this.dialog = null;
  }

  async open() {
    const url = observerUrl();
    if (!this.dialog) this.dialog = this.build();
    const d = this.dialog;
    d.querySelector('.share-url').textContent = url;
    d.querySelector('.share-presenter').textContent = `${url}?presenter`;
    const { default: qrcode } = await import('qrcode-generator');
    const qr = qrcode(0, 'M');
    qr.addData(url);
    qr.make();
    const box = d.querySelector('.qr');
    box.innerHTML = qr.createSvgTag({ cellSize: 4, margin: 4, scalable: true });
    box.dataset.encodes = url;
    if (!d.open) d.showModal();
  }

  build() {
    const copy = el('button', { type: 'button', class: 'copy' }, 'Copy');
    copy.addEventListener('click', async () => {
      const url = this.dialog.querySelector('.share-url').textContent;
      try {
        await navigator.clipboard.writeText(url);
        copy.textContent = 'Copied';
      } catch {
        getSelection().selectAllChildren(this.dialog.querySelector('.share-url'));
        copy.textContent = 'Selected: copy it';
      }
    });
    const d = el(
      'dialog',
      { id: 'share', class: 'share', 'aria-label': 'Join this class' },
      el('h2', {}, 'Join this class'),
      el('p', {}, 'Students open this address (or scan the code) to watch:'),
      el('div', { class: 'share-line' }, el('code', { class: 'share-url' }), copy),
      el('div', { class: 'qr', role: 'img', 'aria-label': 'QR code of the address' }),
      el('p', { class: 'note' }, 'For the projector (big readouts, no controls): ', el('code', { class: 'share-presenter' })),
      el('form', { method: 'dialog' }, el('button', { class: 'close' }, 'Close')),
    );
    document.body.append(d);
    return d;
  }
}
