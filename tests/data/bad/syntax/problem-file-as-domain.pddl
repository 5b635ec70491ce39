; input: domain
; expect error at "problem": this is a problem file
(define (problem p1)
  (:domain bw)
  (:objects a b c - block)
  (:init (clear a) (clear b) (ontable a) (on b c) (handempty)
         (= (total-cost) 0) (= (weight a) 1) (= (weight b) 2) (= (weight c) 3))
  (:goal (and (on a b) (not (clear c))))
  (:metric minimize (total-cost)))
