// The top matches in the manner of the paper's Figures 6-8: for each, the query's and the
// match's co-planar image pairs with the rays drawn, the two intensity profiles on one
// chart, both label profiles as colour strips, and the distances of both stages.
import { rgb } from './tf_editor.js';

const el = (tag, attrs = {}, children = []) => {
  const e = document.createElement(tag);
  Object.assign(e, attrs);
  for (const c of children) e.append(c);
  return e;
};

function profileChart(query, match, width = 300, height = 90) {
  const c = el('canvas', { width, height, className: 'profile' });
  const ctx = c.getContext('2d');
  const all = query.concat(match);
  const lo = Math.min(...all), hi = Math.max(...all, lo + 1);
  const n = Math.max(query.length, match.length);
  ctx.fillStyle = '#111';
  ctx.fillRect(0, 0, width, height);
  const plot = (values, colour) => {
    ctx.strokeStyle = colour;
    ctx.lineWidth = 1.5;
    ctx.beginPath();
    values.forEach((v, i) => {
      const x = (i / Math.max(1, n - 1)) * (width - 4) + 2, y = height - 4 - ((v - lo) / (hi - lo)) * (height - 8);
      (i ? ctx.lineTo : ctx.moveTo).call(ctx, x, y);
    });
    ctx.stroke();
  };
  plot(query, '#ffdd00');
  plot(match, '#50c8ff');
  ctx.fillStyle = '#aaa';
  ctx.font = '10px sans-serif';
  ctx.fillText(`${Math.round(hi)} HU`, 4, 11);
  ctx.fillText(`${Math.round(lo)} HU`, 4, height - 4);
  return c;
}

function labelStrip(labels, colourOf, samples, width = 300) {
  const c = el('canvas', { width, height: 8, className: 'labels' });
  const ctx = c.getContext('2d');
  labels.forEach((l, i) => {
    ctx.fillStyle = colourOf(l);
    ctx.fillRect((i / samples) * width, 0, Math.ceil(width / samples) + 1, 8);
  });
  return c;
}

export function renderMatches(container, result, kb) {
  container.replaceChildren();
  const names = kb.vocabulary;
  const colourOf = (name) => (kb.colours[name] ? rgb(kb.colours[name]) : '#555');
  const q = result.query;
  result.matches.forEach((m, rank) => {
    const samples = Math.max(q.profile.length, m.profile.length);
    const distances = [
      m.image_distance >= 0 ? `image ${m.image_distance.toFixed(3)}` : null,
      m.profile_distance >= 0 ? `DTW ${m.profile_distance.toFixed(1)}` : null,
    ].filter(Boolean).join(' · ');
    const soiChips = m.sois.map((s) => el('span', { className: 'chip', textContent: s, style: `border-color:${colourOf(s)}` }));
    const card = el('div', { className: 'match' }, [
      el('div', { className: 'match-head' }, [
        el('b', { textContent: `#${rank + 1}` }), ` ${m.volume} · ray ${m.ray_id} · `,
        el('span', { className: 'distances', textContent: distances,
          title: 'image: CNN feature distance of the co-planar image pairs · DTW: warping distance of the intensity profiles · lower is closer' }),
        ' ', ...soiChips,
      ]),
      el('div', { className: 'pair' }, [
        el('figure', {}, [el('img', { src: q.images[0], alt: 'query image A' }), el('img', { src: q.images[1], alt: 'query image B' }),
          el('figcaption', { textContent: 'query' })]),
        el('figure', {}, [el('img', { src: m.images[0], alt: 'match image A' }), el('img', { src: m.images[1], alt: 'match image B' }),
          el('figcaption', { textContent: 'match' })]),
      ]),
      profileChart(q.profile, m.profile),
      labelStrip(result.sample_labels, colourOf, samples),
      labelStrip(m.labels.map((l) => names[l]), colourOf, samples),
      el('div', { className: 'legend', textContent: 'yellow: query profile and its transferred labels · blue: the match and its labels' }),
    ]);
    container.append(card);
  });
}
