// Two DOM helpers the panel's parts share: build an element, and write a text only when it
// changes (the panel refreshes a few times a second).

/** `el('button', {class: 'x', onclick: fn, 'aria-label': 'y'}, 'text', child)`. */
export function el(tag, attrs = {}, ...children) {
  const e = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs)) {
    if (k === 'class') e.className = v;
    else if (k.startsWith('on')) e.addEventListener(k.slice(2), v);
    else e.setAttribute(k, v);
  }
  for (const c of children) e.append(c);
  return e;
}

export function setText(node, text) {
  if (node.textContent !== text) node.textContent = text;
}
